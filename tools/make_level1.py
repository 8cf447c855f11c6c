#!/usr/bin/env python3
"""Writes levels/level1/: the game's first level, a whitebox in two streamed scenes
(docs/game.md, "Level 1"; docs/level-format.md for every key used here).

    python3 tools/make_level1.py    # from the repository root

The robot walks along -Z. What it teaches, in order, each next step in view of the one before:
1. walk: the entry floor (scene `entry`, loaded at start);
2. walk up a wall: the floor meets block B1's wall through an `l_inside` source, and its top
   edge through an `l_outside` source, onto the top T1 (3 m up);
3. toggle a generator: G1 at the end of T1 switches on the gravity of the underside of the
   slab S that hangs ahead, above T1's level in the `hall` scene (a reference by GUID into the
   other scene);
4. drop onto a surface whose gravity is on its underside: walking off T1's end, the robot
   drifts into S's underside field and falls up onto it, the camera turning over;
5. the final puzzle: hanging from S, G2 swaps S's underside for the hall floor's gravity; the
   robot falls to the floor, and so does a crate hanging from S above a trench that no robot
   can cross or jump; the crate fills it, and the robot walks over it to the exit.

Scene `hall` streams in when the robot walks through the volume on the entry floor. Geometry is
boxes in embedded buffers; every generator has a material of its own (it glows when on).
"""
import base64, json, math, os, struct

from make_stream_level import box  # the same axis-aligned box (24 vertices, outward normals)

OUT = os.path.join(os.path.dirname(__file__), '..', 'levels', 'level1')

G1 = '1e7e1000-0000-4000-8000-0000000000a1'
G2 = '1e7e1000-0000-4000-8000-0000000000a2'
UNDERSIDE = '1e7e1000-0000-4000-8000-0000000000b1'
HALL_FLOOR = '1e7e1000-0000-4000-8000-0000000000b2'
CRATE = '1e7e1000-0000-4000-8000-0000000000c1'

# Rotation about Y by -90 degrees: the L sources' local +X (their floor's direction) along
# world +Z, local +Y up.
ROT_Y_M90 = [0.0, -math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)]
# Half a turn about X: a plane source pulling up (towards the underside of a slab).
ROT_X_180 = [1.0, 0.0, 0.0, 0.0]


class Doc:
    def __init__(self, name):
        self.name = name
        self.data = bytearray()
        self.views, self.accessors, self.meshes, self.nodes, self.materials = [], [], [], [], []
        self.material_index = {}

    def material(self, name, colour, metallic=0.0, roughness=0.8, emissive=None, extras=None):
        if name in self.material_index:
            return self.material_index[name]
        m = {'name': name, 'pbrMetallicRoughness': {
            'baseColorFactor': colour + [1.0], 'metallicFactor': metallic, 'roughnessFactor': roughness}}
        if emissive:
            m['emissiveFactor'] = emissive
            m['extensions'] = {'KHR_materials_emissive_strength': {'emissiveStrength': 4.0}}
        if extras:
            m['extras'] = extras
        self.materials.append(m)
        self.material_index[name] = len(self.materials) - 1
        return len(self.materials) - 1

    def mesh(self, boxes, material):
        """One mesh of boxes given in the node's local space."""
        pos, nor, idx = [], [], []
        for c, h in boxes:
            p, n, i = box(c, h)
            off = len(pos)
            pos += p
            nor += n
            idx += [off + k for k in i]
        acc = []
        for rows, kind in ((pos, 'VEC3'), (nor, 'VEC3')):
            self.views.append({'buffer': 0, 'byteOffset': len(self.data), 'byteLength': len(rows) * 12})
            self.data += b''.join(struct.pack('<3f', *r) for r in rows)
            a = {'bufferView': len(self.views) - 1, 'componentType': 5126, 'count': len(rows), 'type': kind}
            if rows is pos:
                a['min'] = [min(r[k] for r in rows) for k in range(3)]
                a['max'] = [max(r[k] for r in rows) for k in range(3)]
            self.accessors.append(a)
            acc.append(len(self.accessors) - 1)
        self.views.append({'buffer': 0, 'byteOffset': len(self.data), 'byteLength': len(idx) * 4})
        self.data += b''.join(struct.pack('<I', i) for i in idx)
        self.accessors.append({'bufferView': len(self.views) - 1, 'componentType': 5125,
                               'count': len(idx), 'type': 'SCALAR'})
        self.meshes.append({'primitives': [{'attributes': {'POSITION': acc[0], 'NORMAL': acc[1]},
                                            'indices': len(self.accessors) - 1, 'material': material}]})
        return len(self.meshes) - 1

    def node(self, name, translation=None, rotation=None, mesh=None, extras=None, **more):
        n = {'name': name}
        if translation:
            n['translation'] = translation
        if rotation:
            n['rotation'] = rotation
        if mesh is not None:
            n['mesh'] = mesh
        if extras:
            n['extras'] = extras
        n.update(more)
        self.nodes.append(n)
        return len(self.nodes) - 1

    def solid(self, name, center, half, material, extras=None):
        """A box node placed at `center` (its mesh local)."""
        return self.node(name, list(center), mesh=self.mesh([((0, 0, 0), half)], material), extras=extras)

    def write(self, path, extensions=None):
        doc = {
            'asset': {'version': '2.0', 'generator': 'tools/make_level1.py'},
            'scene': 0,
            'scenes': [{'name': self.name, 'nodes': list(range(len(self.nodes)))}],
            'nodes': self.nodes,
            'meshes': self.meshes,
            'materials': self.materials,
            'buffers': [{'byteLength': len(self.data),
                         'uri': 'data:application/octet-stream;base64,' + base64.b64encode(bytes(self.data)).decode()}],
            'bufferViews': self.views,
            'accessors': self.accessors,
        }
        if extensions:
            doc.update(extensions)
        doc['extensionsUsed'] = ['KHR_materials_emissive_strength'] + (
            ['KHR_lights_punctual'] if extensions else [])
        with open(path, 'w') as f:
            json.dump(doc, f, indent=1)
            f.write('\n')


def generator(doc, name, guid, at, toggles, colour, on=True):
    """A generator: a pillar with a glowing head of its own material."""
    body = doc.material('generator-body', [0.25, 0.26, 0.3], metallic=0.8, roughness=0.4)
    # The source's generator shader (docs/level-format.md, GeneratorEnergy): its rim and core
    # in the generator's colour, its state the generator's (the game switches it).
    head = doc.material(name + '-glow', [0.1, 0.1, 0.1], emissive=colour, extras={
        'shader': 'GeneratorEnergy',
        'rim_color': [round(c * 5.0, 3) for c in colour],
        'inner_color': [round(c * 1.5, 3) for c in colour],
        'window_color': [2.5, 2.5, 2.8], 'window_size': 0.05,
        'noise_scale': 9.0, 'overlay_scale': 23.0, 'star_cell': 3,
        'on': on})
    pillar = doc.mesh([((0, 0, 0), (0.2, 0.4, 0.2))], body)
    doc.node(name + '-pillar', list(at), mesh=pillar)
    lamp = doc.mesh([((0, 0, 0), (0.16, 0.08, 0.16))], head)
    up = 0.48 if at[1] < 3.5 or name == 'G1' else -0.48
    return doc.node(name, [at[0], at[1] + up, at[2]], mesh=lamp, extras={
        'guid': guid, 'generator': {'toggles': toggles, 'radius': 2.6, 'on': on}})


def entry():
    d = Doc('entry')
    floor = d.material('floor', [0.55, 0.55, 0.52])
    wall = d.material('wall', [0.42, 0.44, 0.47])
    top = d.material('ledge', [0.62, 0.6, 0.55])
    d.solid('F1', (0, -0.25, -4.5), (3, 0.25, 7.5), floor)
    d.solid('B1', (0, 1.5, -15), (3, 1.5, 3), wall)
    d.solid('T1-rim', (0, 3.02, -15.5), (2.6, 0.02, 2.4), top)
    # Side walls along the entry floor, low, so the camera sees over them.
    d.solid('F1-left', (-3.2, 0.4, -4.5), (0.2, 0.4, 7.5), wall)
    d.solid('F1-right', (3.2, 0.4, -4.5), (0.2, 0.4, 7.5), wall)
    d.node('spawn', [0, 0.26, 1.0], extras={'spawn': {}})
    # The floor's pull up to the corner's axis (z = -10.5).
    d.node('entry-floor', [0, 0, -3.75], extras={'gravity': {
        'shape': 'finite_plane', 'strength': 9.81, 'half': [3.4, 6.75], 'range': 1.5}})
    # Floor to wall: the concave corner (rounded over 1.5 m, so its field is seamless) and the
    # wall up to y = 2.95.
    d.node('entry-corner', [0, 1.5, -10.5], ROT_Y_M90, extras={'gravity': {
        'shape': 'l_inside', 'strength': 9.81, 'radius': 1.5, 'floor': 0.0, 'wall': 1.45,
        'half_depth': 3.0, 'range': 1.5}})
    # Wall to top: the convex edge, modelled 5 cm round (the block's edge is sharp: a larger
    # radius would put the modelled surface inside the real one and weaken the pull over the
    # edge), with a full pull to 1 m so the robot stays on as it goes over; then T1 to its end
    # (z = -18).
    d.node('entry-edge', [0, 2.95, -12.05], ROT_Y_M90, extras={'gravity': {
        'shape': 'l_outside', 'strength': 9.81, 'radius': 0.05, 'floor': 5.95, 'wall': 0.0,
        'half_depth': 3.0, 'range': 3.0}})
    d.node('T1-checkpoint', [0, 3.26, -13.5], extras={'checkpoint': {'radius': 1.2}})
    generator(d, 'G1', G1, (2.3, 3.4, -16.8), [{'ref': UNDERSIDE}], [0.2, 0.9, 1.0], on=False)
    d.node('to-hall', [0, 1.5, -6.0], extras={'stream': {'size': [6, 3, 3], 'load': ['hall']}})
    d.node('sun', rotation=[-0.3799, 0.2209, 0.0928, 0.8936],
           extensions={'KHR_lights_punctual': {'light': 0}})
    d.write(os.path.join(OUT, 'entry.gltf'), {'extensions': {'KHR_lights_punctual': {'lights': [
        {'type': 'directional', 'name': 'sun', 'color': [1.0, 0.96, 0.9], 'intensity': 2000.0}]}}})


def hall():
    d = Doc('hall')
    floor = d.material('hall-floor', [0.5, 0.5, 0.47])
    slab = d.material('slab', [0.35, 0.37, 0.42], metallic=0.6, roughness=0.5)
    wall = d.material('hall-wall', [0.42, 0.44, 0.47])
    crate = d.material('crate', [0.7, 0.42, 0.16], roughness=0.7)
    exit_m = d.material('exit', [0.1, 0.1, 0.1], emissive=[0.3, 1.0, 0.35])
    # S: the slab hanging ahead of T1, its underside at y = 4.4.
    d.solid('S', (0, 4.6, -26), (3, 0.2, 7), slab)
    # Its pull reaches 2 m down and starts right at T1's end (a metre before the slab), so a
    # robot walking off T1 is caught at once, whatever its drift.
    d.node('hall-underside', [0, 4.4, -25.5], ROT_X_180, extras={'guid': UNDERSIDE, 'gravity': {
        'shape': 'finite_plane', 'strength': 9.81, 'half': [3.4, 7.5], 'range': 2.0,
        'enabled': False}})
    # The hall floor, in two parts either side of a trench 4.2 m wide and 1.6 m deep: wider
    # than the robot's jump carries it (about 3.3 m at walking speed) and deeper than it
    # jumps (about 1.3 m), so only the crate gets it across.
    d.solid('H1', (0, -0.925, -22.95), (3, 0.925, 4.95), floor)
    d.solid('H2', (0, -0.925, -36.05), (3, 0.925, 3.95), floor)
    d.solid('trench-bottom', (0, -1.725, -30), (3, 0.125, 2.1), wall)
    d.solid('hall-left', (-3.2, 0.1, -29), (0.2, 1.95, 11), wall)
    d.solid('hall-right', (3.2, 0.1, -29), (0.2, 1.95, 11), wall)
    d.solid('hall-end', (0, 1.5, -40.2), (3.4, 3.35, 0.2), wall)
    d.node('hall-floor', [0, -1.6, -29], extras={'guid': HALL_FLOOR, 'gravity': {
        'shape': 'finite_plane', 'strength': 9.81, 'half': [3.4, 11.0], 'range': 8.0,
        'enabled': False}})
    # The crate (a bin as big as the trench), hanging from S above it: the underside's pull
    # holds it there; it falls when the floor's gravity takes over, and fills the trench.
    d.solid('crate', (0, 3.6, -30), (2.9, 0.8, 2.0), crate, extras={'guid': CRATE, 'crate': {}})
    generator(d, 'G2', G2, (2.3, 3.99, -23.5), ['hall-underside', 'hall-floor'], [1.0, 0.6, 0.15])
    d.solid('exit-pad', (0, 0.01, -37.5), (0.8, 0.01, 0.8), exit_m)
    d.node('exit', [0, 0.3, -37.5], extras={'exit': {'radius': 1.0}})
    d.write(os.path.join(OUT, 'hall.gltf'))


def main():
    os.makedirs(OUT, exist_ok=True)
    entry()
    hall()
    with open(os.path.join(OUT, 'level.json'), 'w') as f:
        json.dump({'name': 'level 1', 'scenes': [
            {'name': 'entry', 'file': 'entry.gltf', 'start': True},
            {'name': 'hall', 'file': 'hall.gltf'}]}, f, indent=1)
        f.write('\n')
    print('wrote', os.path.normpath(OUT))


if __name__ == '__main__':
    main()
