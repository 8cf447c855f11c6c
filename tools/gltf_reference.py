#!/usr/bin/env python3
"""Independent reference for engine-core's glTF import tests.

Computes, for every sample model, the per-scene numbers `game inspect` reports, with its own
code path (pure Python: its own base64/struct decoding, sparse accessors, TRS-to-matrix maths),
following the definitions in docs/inspect.md. The Rust tests compare the importer's results
with the JSON this writes:

    python3 tools/gltf_reference.py test-assets/gltf > engine-core/tests/data/sample_expectations.json
"""
import base64, json, math, os, struct, sys

COMP = {5120: ('b', 1), 5121: ('B', 1), 5122: ('h', 2), 5123: ('H', 2), 5125: ('I', 4), 5126: ('f', 4)}
DIMS = {'SCALAR': 1, 'VEC2': 2, 'VEC3': 3, 'VEC4': 4}


def buffers_of(j, folder):
    out = []
    for b in j.get('buffers', []):
        uri = b['uri']
        if uri.startswith('data:'):
            out.append(base64.b64decode(uri.split(',', 1)[1]))
        else:
            out.append(open(os.path.join(folder, uri), 'rb').read())
    return out


def read_accessor(j, bufs, index):
    a = j['accessors'][index]
    fmt, size = COMP[a['componentType']]
    dims = DIMS[a['type']]
    count = a['count']
    vals = [[0.0] * dims for _ in range(count)]
    if 'bufferView' in a:
        v = j['bufferViews'][a['bufferView']]
        data = bufs[v['buffer']]
        base = v.get('byteOffset', 0) + a.get('byteOffset', 0)
        stride = v.get('byteStride', size * dims)
        for i in range(count):
            vals[i] = list(struct.unpack_from('<' + fmt * dims, data, base + i * stride))
    sp = a.get('sparse')
    if sp:
        iv = j['bufferViews'][sp['indices']['bufferView']]
        ifmt, isize = COMP[sp['indices']['componentType']]
        vv = j['bufferViews'][sp['values']['bufferView']]
        for k in range(sp['count']):
            t = struct.unpack_from('<' + ifmt, bufs[iv['buffer']], iv.get('byteOffset', 0) + sp['indices'].get('byteOffset', 0) + k * isize)[0]
            vals[t] = list(struct.unpack_from('<' + fmt * dims, bufs[vv['buffer']], vv.get('byteOffset', 0) + sp['values'].get('byteOffset', 0) + k * size * dims))
    return vals


def mat_mul(a, b):  # 4x4 row-major lists
    return [[sum(a[r][k] * b[k][c] for k in range(4)) for c in range(4)] for r in range(4)]


def local_matrix(n):
    if 'matrix' in n:
        m = n['matrix']  # column-major
        return [[m[c * 4 + r] for c in range(4)] for r in range(4)]
    tx, ty, tz = n.get('translation', [0, 0, 0])
    x, y, z, w = n.get('rotation', [0, 0, 0, 1])
    sx, sy, sz = n.get('scale', [1, 1, 1])
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    s = [sx, sy, sz]
    t = [tx, ty, tz]
    return [[r[i][0] * s[0], r[i][1] * s[1], r[i][2] * s[2], t[i]] for i in range(3)] + [[0, 0, 0, 1]]


def triangles(j, prim, bufs):
    mode = prim.get('mode', 4)
    if mode not in (4, 5, 6):
        return None
    n = j['accessors'][prim['indices']]['count'] if 'indices' in prim else j['accessors'][prim['attributes']['POSITION']]['count']
    return n // 3 if mode == 4 else max(n - 2, 0)


def scene_report(j, bufs, scene):
    rep = {'name': scene.get('name'), 'nodes': 0, 'primitives': 0, 'vertices': 0, 'triangles': 0,
           'materials': 0, 'textures': 0, 'lights': {'directional': 0, 'point': 0, 'spot': 0}, 'cameras': 0, 'aabb': None}
    mats, texs = set(), set()
    lo, hi = [math.inf] * 3, [-math.inf] * 3
    lights = j.get('extensions', {}).get('KHR_lights_punctual', {}).get('lights', [])
    stack = [(i, [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) for i in scene.get('nodes', [])]
    while stack:
        i, parent = stack.pop()
        n = j['nodes'][i]
        world = mat_mul(parent, local_matrix(n))
        rep['nodes'] += 1
        if 'camera' in n:
            rep['cameras'] += 1
        l = n.get('extensions', {}).get('KHR_lights_punctual')
        if l is not None:
            rep['lights'][lights[l['light']]['type']] += 1
        if 'mesh' in n:
            for p in j['meshes'][n['mesh']]['primitives']:
                t = triangles(j, p, bufs)
                if t is None:
                    continue
                rep['primitives'] += 1
                rep['triangles'] += t
                rep['vertices'] += 3 * t if 'NORMAL' not in p['attributes'] else j['accessors'][p['attributes']['POSITION']]['count']
                if 'material' in p:
                    mats.add(p['material'])
                    m = j['materials'][p['material']]
                    pbr = m.get('pbrMetallicRoughness', {})
                    def tex_key(info):
                        t = j['textures'][info['index']]
                        return (t['source'], t.get('sampler'))
                    if 'baseColorTexture' in pbr:
                        texs.add(('base',) + tex_key(pbr['baseColorTexture']))
                    if 'normalTexture' in m:
                        texs.add(('normal',) + tex_key(m['normalTexture']))
                    srcs = [pbr.get('metallicRoughnessTexture'), m.get('occlusionTexture'), m.get('emissiveTexture')]
                    if any(srcs):
                        first = next(s for s in srcs if s)
                        key = tuple(j['textures'][s['index']]['source'] if s else None for s in srcs)
                        texs.add(('mask',) + key + (j['textures'][first['index']].get('sampler'),))
                for v in read_accessor(j, bufs, p['attributes']['POSITION']):
                    w = [sum(world[r][c] * (v + [1])[c] for c in range(4)) for r in range(3)]
                    lo = [min(a, b) for a, b in zip(lo, w)]
                    hi = [max(a, b) for a, b in zip(hi, w)]
        for c in reversed(n.get('children', [])):
            stack.append((c, world))
    rep['materials'] = len(mats)
    rep['textures'] = len(texs)
    if lo[0] <= hi[0]:
        rep['aabb'] = [lo, hi]
    return rep


def main():
    root = sys.argv[1]
    out = {}
    for model in sorted(os.listdir(root)):
        folder = os.path.join(root, model)
        files = [f for f in os.listdir(folder) if f.endswith('.gltf')]
        if not files:
            continue
        j = json.load(open(os.path.join(folder, files[0])))
        bufs = buffers_of(j, folder)
        out[model + '/' + files[0]] = {'default_scene': j.get('scene'), 'scenes': [scene_report(j, bufs, s) for s in j.get('scenes', [])]}
    json.dump(out, sys.stdout, indent=1)
    print()


main()
