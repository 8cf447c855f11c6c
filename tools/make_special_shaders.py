#!/usr/bin/env python3
"""Writes test-assets/special/special_shaders.gltf: one box per special shader of the source
game (Ice with a KHR_materials_volume thickness, EmissionGradient, GeneratorEnergy) beside a
Lit one on a floor, and a row of the four triplanar kinds above them (their textures embedded
as PNG data URIs, TriplanarVegetation's and TriplanarEnvironment's layers named by texture
index in `extras.layers`, the environment box painted through COLOR_0), a sun behind them and
a camera; what `game render` and `game view` are checked to draw without magenta
(game/tests/render.rs, view.rs).

    python3 tools/make_special_shaders.py    # from the repository root
"""
import base64, json, os, struct, zlib

from make_stream_level import box

OUT = os.path.join(os.path.dirname(__file__), '..', 'test-assets', 'special')

# (name, centre, half size, material)
BOXES = [
    ('floor', (0, -0.05, 0), (3, 0.05, 2), 0),
    ('lit', (-1.65, 0.4, 0), (0.3, 0.4, 0.3), 1),
    ('ice', (-0.55, 0.5, 0), (0.35, 0.5, 0.15), 2),
    ('cable', (0.55, 0.08, 0.3), (0.6, 0.08, 0.08), 3),
    ('generator', (1.6, 0.45, 0), (0.3, 0.45, 0.3), 4),
    ('triplanar', (-1.65, 1.3, -0.6), (0.22, 0.22, 0.22), 5),
    ('triplanar normal', (-0.55, 1.3, -0.6), (0.22, 0.22, 0.22), 6),
    ('vegetation', (0.55, 1.3, -0.6), (0.22, 0.22, 0.22), 7),
    ('environment', (1.65, 1.3, -0.6), (0.22, 0.22, 0.22), 8),
]


def png(w, h, texel):
    """A w x h RGBA8 PNG of texel(x, y) -> (r, g, b, a), as a data URI."""
    raw = b''.join(b'\x00' + bytes(c for x in range(w) for c in texel(x, y)) for y in range(h))

    def chunk(kind, body):
        return (struct.pack('>I', len(body)) + kind + body +
                struct.pack('>I', zlib.crc32(kind + body) & 0xffffffff))
    data = (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0)) +
            chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))
    return 'data:image/png;base64,' + base64.b64encode(data).decode()


# Textures 0..5: a brick-like checker, a bumpy normal map, moss, and three paint layers.
IMAGES = [
    png(8, 8, lambda x, y: (150, 70, 50, 255) if (x + (y // 2) * 2) % 4 else (90, 80, 75, 255)),
    png(8, 8, lambda x, y: (128 + (40 if x % 4 < 2 else -40), 128 + (40 if y % 4 < 2 else -40),
                            230, 255)),
    png(4, 4, lambda x, y: (60, 150 + 10 * ((x + y) % 2), 50, 255)),
    png(4, 4, lambda x, y: (200, 60, 40, 255)),
    png(4, 4, lambda x, y: (40, 180, 70, 255)),
    png(4, 4, lambda x, y: (40, 70, 210, 255)),
]
# Vertex colours of the environment box, one per face (+X, -X, +Y, -Y, +Z, -Z): unpainted,
# blue (the face the camera sees on the left), green, red, green (the front), red.
PAINT = [(0, 0, 0, 1), (0, 0, 1, 1), (0, 1, 0, 1), (1, 0, 0, 1), (0, 1, 0, 1), (1, 0, 0, 1)]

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
    {'name': 'triplanar', 'pbrMetallicRoughness': {'baseColorTexture': {'index': 0},
                                                   'metallicFactor': 0, 'roughnessFactor': 0.7},
     'extras': {'shader': 'Triplanar', 'scale': 2.0, 'sharpness': 8}},
    {'name': 'triplanar normal',
     'pbrMetallicRoughness': {'baseColorTexture': {'index': 0}, 'metallicFactor': 0,
                              'roughnessFactor': 0.6},
     'normalTexture': {'index': 1}, 'extras': {'shader': 'TriplanarNormal', 'scale': 2.0}},
    {'name': 'vegetation', 'pbrMetallicRoughness': {'baseColorTexture': {'index': 0},
                                                    'metallicFactor': 0, 'roughnessFactor': 0.8},
     'extras': {'shader': 'TriplanarVegetation', 'scale': 2.0, 'layers': [2], 'cover': 0.5,
                'up': [0, 0, 1]}},
    {'name': 'environment', 'pbrMetallicRoughness': {'baseColorTexture': {'index': 0},
                                                     'metallicFactor': 0, 'roughnessFactor': 0.8},
     'extras': {'shader': 'TriplanarEnvironment', 'scale': 2.0, 'layers': [3, 4, 5]}},
]


def main():
    data = b''
    views, accessors, meshes, nodes = [], [], [], []
    for name, c, h, mat in BOXES:
        pos, nor, idx = box(c, h)
        first = len(accessors)
        streams = [(pos, '<3f', 'VEC3'), (nor, '<3f', 'VEC3')]
        if name == 'environment':
            streams.append(([PAINT[k // 4] for k in range(len(pos))], '<4f', 'VEC4'))
        for values, fmt, kind in streams:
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
        attributes = {'POSITION': first, 'NORMAL': first + 1}
        if len(streams) == 3:
            attributes['COLOR_0'] = first + 2
        meshes.append({'name': name, 'primitives': [{
            'attributes': attributes, 'indices': len(accessors) - 1, 'material': mat}]})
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
        'images': [{'uri': uri} for uri in IMAGES],
        'textures': [{'source': i} for i in range(len(IMAGES))],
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
