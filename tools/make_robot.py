#!/usr/bin/env python3
"""Writes game/assets/robot.gltf: the game's quadruped robot (docs/game.md, "The robot").

    python3 tools/make_robot.py    # from the repository root

Rigid parts, one node each, all at the root (the game sets every part's world matrix each frame):
- `body`: a 0.19 x 0.07 x 0.29 m slab (inside the IK rig's six 5 cm body spheres) with a darker
  top plate, facing +Z;
- `eye`: an emissive strip on the body's front;
- `leg<i>.<s>` for legs i = 0..3 (front left, front right, back left, back right, the order of
  engine-ik's `Rig::robot`) and segments s = 0..2 (hip to knee, knee to ankle, ankle to foot):
  a prism along +Y from y = 0 (the joint) to y = the bone's length, 24 mm wide at the joint,
  tapering to 8 mm at the foot's tip, so the tip is what touches the ground.

Bone lengths are the rig's rest lengths (FABRIK keeps them); the game checks each segment's
length against the rig when it loads the model. Licence: ours, as the rest of the repository.
"""
import base64, json, math, os, struct

OUT = os.path.join(os.path.dirname(__file__), '..', 'game', 'assets', 'robot.gltf')

# The rig's rest joints, per leg (engine-ik rig.rs, Rig::robot): out = (0.866, 0, 0.5).
BONES = [math.hypot(0.09, 0.08), math.hypot(0.10, 0.10), math.hypot(0.03, 0.13)]


def prism(y0, y1, w0, w1, d0, d1):
    """A box-like prism along Y: half widths (x) w0 -> w1 and half depths (z) d0 -> d1."""
    c = [(-w0, y0, -d0), (w0, y0, -d0), (w0, y0, d0), (-w0, y0, d0),
         (-w1, y1, -d1), (w1, y1, -d1), (w1, y1, d1), (-w1, y1, d1)]
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    pos, nor, idx = [], [], []
    for q in quads:
        a, b, cc = [c[k] for k in q[:3]]
        u = [b[k] - a[k] for k in range(3)]
        v = [cc[k] - a[k] for k in range(3)]
        n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        ln = math.sqrt(sum(x * x for x in n)) or 1.0
        n = [x / ln for x in n]
        base = len(pos)
        for k in q:
            pos.append(c[k])
            nor.append(n)
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return pos, nor, idx


def box(cx, cy, cz, hx, hy, hz):
    p, n, i = prism(-hy, hy, hx, hx, hz, hz)
    return [(x + cx, y + cy, z + cz) for x, y, z in p], n, i


def main():
    meshes = [
        ('body', [box(0, 0, 0, 0.095, 0.035, 0.145)], 0),
        ('plate', [box(0, 0.036, -0.01, 0.07, 0.004, 0.10)], 1),
        ('eye', [box(0, 0.01, 0.146, 0.06, 0.012, 0.003)], 2),
        ('upper', [prism(0.0, BONES[0], 0.012, 0.011, 0.012, 0.011)], 1),
        ('lower', [prism(0.0, BONES[1], 0.011, 0.009, 0.011, 0.009)], 1),
        ('foot', [prism(0.0, BONES[2], 0.009, 0.004, 0.009, 0.004)], 3),
    ]
    data = bytearray()
    views, accessors, gltf_meshes = [], [], []
    for name, parts, material in meshes:
        pos, nor, idx = [], [], []
        for p, n, i in parts:
            off = len(pos)
            pos += p
            nor += n
            idx += [off + k for k in i]
        prims = {}
        for key, rows, fmt, kind in (('POSITION', pos, '<3f', 'VEC3'), ('NORMAL', nor, '<3f', 'VEC3')):
            views.append({'buffer': 0, 'byteOffset': len(data), 'byteLength': len(rows) * 12})
            data += b''.join(struct.pack(fmt, *r) for r in rows)
            acc = {'bufferView': len(views) - 1, 'componentType': 5126, 'count': len(rows), 'type': kind}
            if key == 'POSITION':
                acc['min'] = [min(r[k] for r in rows) for k in range(3)]
                acc['max'] = [max(r[k] for r in rows) for k in range(3)]
            accessors.append(acc)
            prims[key] = len(accessors) - 1
        views.append({'buffer': 0, 'byteOffset': len(data), 'byteLength': len(idx) * 2})
        data += b''.join(struct.pack('<H', i) for i in idx)
        while len(data) % 4:
            data += b'\0'
        accessors.append({'bufferView': len(views) - 1, 'componentType': 5123, 'count': len(idx), 'type': 'SCALAR'})
        gltf_meshes.append({'name': name, 'primitives': [
            {'attributes': prims, 'indices': len(accessors) - 1, 'material': material}]})
    nodes = [{'name': 'body', 'mesh': 0, 'children': [1, 2]},
             {'name': 'plate', 'mesh': 1}, {'name': 'eye', 'mesh': 2}]
    for leg in range(4):
        for seg in range(3):
            nodes.append({'name': 'leg%d.%d' % (leg, seg), 'mesh': 3 + seg})
    doc = {
        'asset': {'version': '2.0', 'generator': 'tools/make_robot.py'},
        'scene': 0,
        'scenes': [{'name': 'robot', 'nodes': [0] + list(range(3, len(nodes)))}],
        'nodes': nodes,
        'meshes': gltf_meshes,
        'materials': [
            {'name': 'robot-shell', 'pbrMetallicRoughness': {
                'baseColorFactor': [0.85, 0.82, 0.74, 1.0], 'metallicFactor': 0.2, 'roughnessFactor': 0.45}},
            {'name': 'robot-metal', 'pbrMetallicRoughness': {
                'baseColorFactor': [0.22, 0.23, 0.25, 1.0], 'metallicFactor': 0.9, 'roughnessFactor': 0.35}},
            {'name': 'robot-eye', 'emissiveFactor': [0.2, 0.9, 1.0], 'pbrMetallicRoughness': {
                'baseColorFactor': [0.05, 0.05, 0.05, 1.0], 'metallicFactor': 0.0, 'roughnessFactor': 0.3}},
            {'name': 'robot-foot', 'pbrMetallicRoughness': {
                'baseColorFactor': [0.9, 0.45, 0.08, 1.0], 'metallicFactor': 0.1, 'roughnessFactor': 0.6}},
        ],
        'buffers': [{'byteLength': len(data),
                     'uri': 'data:application/octet-stream;base64,' + base64.b64encode(bytes(data)).decode()}],
        'bufferViews': views,
        'accessors': accessors,
    }
    with open(OUT, 'w') as f:
        json.dump(doc, f, indent=1)
        f.write('\n')
    print('wrote', os.path.normpath(OUT))


if __name__ == '__main__':
    main()
