#!/usr/bin/env python3
"""Writes test-assets/special/special_shaders.gltf: one box per special shader of the source
game (Ice with a KHR_materials_volume thickness, EmissionGradient, GeneratorEnergy) beside a
Lit one on a floor, a sun behind them and a camera; what `game render` and `game view` are
checked to draw without magenta (game/tests/render.rs, view.rs).

    python3 tools/make_special_shaders.py    # from the repository root
"""
import base64, json, os, struct

from make_stream_level import box

OUT = os.path.join(os.path.dirname(__file__), '..', 'test-assets', 'special')

# (name, centre, half size, material)
BOXES = [
    ('floor', (0, -0.05, 0), (3, 0.05, 2), 0),
    ('lit', (-1.65, 0.4, 0), (0.3, 0.4, 0.3), 1),
    ('ice', (-0.55, 0.5, 0), (0.35, 0.5, 0.15), 2),
    ('cable', (0.55, 0.08, 0.3), (0.6, 0.08, 0.08), 3),
    ('generator', (1.6, 0.45, 0), (0.3, 0.45, 0.3), 4),
]

MATERIALS = [
    {'name': 'floor', 'pbrMetallicRoughness': {'baseColorFactor': [0.4, 0.4, 0.42, 1],
                                               'metallicFactor': 0, 'roughnessFactor': 0.8}},
    {'name': 'lit', 'pbrMetallicRoughness': {'baseColorFactor': [0.8, 0.3, 0.2, 1],
                                             'metallicFactor': 0, 'roughnessFactor': 0.5}},
    {'name': 'ice', 'pbrMetallicRoughness': {'baseColorFactor': [0.8, 0.9, 1, 1],
                                             'metallicFactor': 0, 'roughnessFactor': 0.2},
     'extensions': {'KHR_materials_volume': {'thicknessFactor': 0.3,
                                             'attenuationDistance': 1.0,
                                             'attenuationColor': [0.7, 0.9, 1.0]}},
     'extras': {'shader': 'Ice', 'tint': [0.5, 0.8, 1.2]}},
    {'name': 'cable', 'pbrMetallicRoughness': {'baseColorFactor': [0.1, 0.1, 0.1, 1],
                                               'metallicFactor': 0, 'roughnessFactor': 0.4},
     'extras': {'shader': 'EmissionGradient', 'axis': [1, 0, 0], 'spacing': 0.4,
                'width': 0.12}},
    {'name': 'generator', 'extras': {'shader': 'GeneratorEnergy'}},
]


def main():
    data = b''
    views, accessors, meshes, nodes = [], [], [], []
    for name, c, h, mat in BOXES:
        pos, nor, idx = box(c, h)
        first = len(accessors)
        for values, fmt, kind in ((pos, '<3f', 'VEC3'), (nor, '<3f', 'VEC3')):
            start = len(data)
            data += b''.join(struct.pack(fmt, *v) for v in values)
            views.append({'buffer': 0, 'byteOffset': start, 'byteLength': len(data) - start})
            acc = {'bufferView': len(views) - 1, 'componentType': 5126, 'count': len(values),
                   'type': kind}
            if kind == 'VEC3' and values is pos:
                acc['min'] = [min(p[k] for p in pos) for k in range(3)]
                acc['max'] = [max(p[k] for p in pos) for k in range(3)]
            accessors.append(acc)
        start = len(data)
        data += b''.join(struct.pack('<I', i) for i in idx)
        views.append({'buffer': 0, 'byteOffset': start, 'byteLength': len(data) - start})
        accessors.append({'bufferView': len(views) - 1, 'componentType': 5125,
                          'count': len(idx), 'type': 'SCALAR'})
        meshes.append({'name': name, 'primitives': [{
            'attributes': {'POSITION': first, 'NORMAL': first + 1}, 'indices': first + 2,
            'material': mat}]})
        nodes.append({'name': name, 'mesh': len(meshes) - 1})
    # A sun low behind the boxes (pointing along its -Z: towards the camera, downwards).
    # (Half a turn about (0, cos 15°, sin 15°): its -Z becomes (0, -0.5, 0.866).)
    nodes.append({'name': 'sun', 'extensions': {'KHR_lights_punctual': {'light': 0}},
                  'rotation': [0.0, 0.9659258, 0.2588190, 0.0]})
    nodes.append({'name': 'camera', 'camera': 0, 'translation': [0, 1.2, 4.2],
                  'rotation': [-0.1305262, 0, 0, 0.9914449]})
    doc = {
        'asset': {'version': '2.0', 'generator': 'tools/make_special_shaders.py'},
        'extensionsUsed': ['KHR_lights_punctual', 'KHR_materials_volume'],
        'scene': 0,
        'scenes': [{'name': 'special shaders', 'nodes': list(range(len(nodes)))}],
        'nodes': nodes,
        'meshes': meshes,
        'materials': MATERIALS,
        'cameras': [{'type': 'perspective',
                     'perspective': {'yfov': 0.7, 'znear': 0.1, 'zfar': 50}}],
        'extensions': {'KHR_lights_punctual': {'lights': [
            {'type': 'directional', 'color': [1, 0.95, 0.9], 'intensity': 2000}]}},
        'accessors': accessors,
        'bufferViews': views,
        'buffers': [{'byteLength': len(data),
                     'uri': 'data:application/octet-stream;base64,' +
                            base64.b64encode(data).decode()}],
    }
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, 'special_shaders.gltf'), 'w') as f:
        json.dump(doc, f, indent=1)
        f.write('\n')


if __name__ == '__main__':
    main()
