#!/usr/bin/env python3
"""Writes levels/stream/: a level of three scenes along the X axis for the streaming work
(docs/level-format.md, "Multi-scene levels"). The hub loads at start; walking east through the
hub's east volume loads `east`, walking west loads `west`; each side unloads the other. A
generator in the hub refers by GUID to a gravity source in `east` (a cross-scene reference).

    python3 tools/make_stream_level.py    # from the repository root

Geometry is boxes (flat floors and a few crates) in embedded buffers; materials differ per
scene so that a frame shows which scenes are drawn.
"""
import base64, json, os, struct

OUT = os.path.join(os.path.dirname(__file__), '..', 'levels', 'stream')

EAST_SOURCE = '5e1f0a00-0000-4000-8000-0000000000e1'
HUB_GENERATOR = '5e1f0a00-0000-4000-8000-0000000000a1'


def box(center, half):
    """24 vertices (4 per face, outward normals) and 36 indices of an axis-aligned box."""
    cx, cy, cz = center
    hx, hy, hz = half
    pos, nor, idx = [], [], []
    faces = [((1, 0, 0), (0, 0, -1), (0, 1, 0)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
             ((0, 1, 0), (1, 0, 0), (0, 0, -1)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
             ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0))]
    for n, u, v in faces:
        base = len(pos)
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            p = [n[k] * (hx, hy, hz)[k] + su * u[k] * (hx, hy, hz)[k] + sv * v[k] * (hx, hy, hz)[k]
                 for k in range(3)]
            pos.append((p[0] + cx, p[1] + cy, p[2] + cz))
            nor.append(n)
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return pos, nor, idx


def scene(name, boxes, colour, extra_nodes):
    """A glTF document: one mesh of all `boxes` plus the extra (empty) nodes."""
    pos, nor, idx = [], [], []
    for c, h in boxes:
        p, n, i = box(c, h)
        off = len(pos)
        pos += p
        nor += n
        idx += [off + k for k in i]
    data = b''.join(struct.pack('<3f', *p) for p in pos)
    data += b''.join(struct.pack('<3f', *n) for n in nor)
    data += b''.join(struct.pack('<I', i) for i in idx)
    lo = [min(p[k] for p in pos) for k in range(3)]
    hi = [max(p[k] for p in pos) for k in range(3)]
    nv = len(pos)
    doc = {
        'asset': {'version': '2.0', 'generator': 'tools/make_stream_level.py'},
        'scene': 0,
        'scenes': [{'name': name, 'nodes': list(range(1 + len(extra_nodes)))}],
        'nodes': [{'name': name + '-geometry', 'mesh': 0}] + extra_nodes,
        'meshes': [{'primitives': [{'attributes': {'POSITION': 0, 'NORMAL': 1}, 'indices': 2,
                                     'material': 0}]}],
        'materials': [{'name': name, 'pbrMetallicRoughness': {
            'baseColorFactor': colour + [1.0], 'metallicFactor': 0.0, 'roughnessFactor': 0.8}}],
        'buffers': [{'byteLength': len(data),
                     'uri': 'data:application/octet-stream;base64,' + base64.b64encode(data).decode()}],
        'bufferViews': [
            {'buffer': 0, 'byteOffset': 0, 'byteLength': nv * 12},
            {'buffer': 0, 'byteOffset': nv * 12, 'byteLength': nv * 12},
            {'buffer': 0, 'byteOffset': nv * 24, 'byteLength': len(idx) * 4}],
        'accessors': [
            {'bufferView': 0, 'componentType': 5126, 'count': nv, 'type': 'VEC3', 'min': lo, 'max': hi},
            {'bufferView': 1, 'componentType': 5126, 'count': nv, 'type': 'VEC3'},
            {'bufferView': 2, 'componentType': 5125, 'count': len(idx), 'type': 'SCALAR'}],
    }
    return doc


def volume(name, x, load=(), unload=()):
    return {'name': name, 'translation': [x, 1.0, 0.0],
            'extras': {'stream': {'size': [4.0, 6.0, 20.0], 'load': list(load), 'unload': list(unload)}}}


def main():
    os.makedirs(OUT, exist_ok=True)
    hub = scene('hub', [((0, -0.5, 0), (10, 0.5, 10)), ((3, 0.5, 2), (0.5, 0.5, 0.5))], [0.6, 0.6, 0.6], [
        volume('to-east', 9.0, load=['east']),
        volume('to-west', -9.0, load=['west']),
        {'name': 'generator', 'translation': [0.0, 0.5, -4.0],
         'extras': {'guid': HUB_GENERATOR, 'generator': {'toggles': {'ref': EAST_SOURCE}}}},
    ])
    east = scene('east', [((25, -0.5, 0), (15, 0.5, 10)), ((22, 0.75, -3), (0.75, 0.75, 0.75)),
                          ((28, 0.5, 4), (0.5, 0.5, 0.5))], [0.8, 0.35, 0.2], [
        volume('east-leaves-west', 14.0, unload=['west']),
        {'name': 'east-gravity', 'translation': [25.0, 0.0, 0.0],
         'extras': {'guid': EAST_SOURCE, 'gravity': {'shape': 'plane', 'strength': 9.81, 'range': 8}}},
    ])
    west = scene('west', [((-25, -0.5, 0), (15, 0.5, 10)), ((-24, 1.0, 2), (1.0, 1.0, 1.0))],
                 [0.2, 0.45, 0.8], [volume('west-leaves-east', -14.0, unload=['east'])])
    for name, doc in (('hub', hub), ('east', east), ('west', west)):
        with open(os.path.join(OUT, name + '.gltf'), 'w') as f:
            json.dump(doc, f, indent=1)
            f.write('\n')
    with open(os.path.join(OUT, 'level.json'), 'w') as f:
        json.dump({'name': 'stream', 'scenes': [
            {'name': 'hub', 'file': 'hub.gltf', 'start': True},
            {'name': 'east', 'file': 'east.gltf'},
            {'name': 'west', 'file': 'west.gltf'}]}, f, indent=1)
        f.write('\n')


if __name__ == '__main__':
    main()
