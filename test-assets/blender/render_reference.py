"""Renders the level of make_level.py with Cycles as a reference for the engine's exposure:
direct light only (no bounces: the engine has no baked GI yet), the Standard view transform
at exposure 0 (no tone curve), no world light, the generator hidden (its shader is not built
yet). Run: blender -b --factory-startup -P render_reference.py -- OUT_DIR
Writes OUT_DIR/reference_cycles.png (160 x 90, sRGB)."""
import os
import sys

import bpy

out = sys.argv[sys.argv.index('--') + 1]
here = os.path.dirname(os.path.abspath(__file__))
# Build the scene exactly as the level was made (the script exports it too, into OUT_DIR).
sys.argv = [sys.argv[0], '--', out]
exec(open(os.path.join(here, 'make_level.py')).read())

scene = bpy.context.scene
bpy.data.objects['generator'].hide_render = True
scene.render.engine = 'CYCLES'
scene.cycles.device = 'CPU'
scene.cycles.samples = 256
scene.cycles.max_bounces = 0
scene.cycles.use_denoising = False
scene.render.resolution_x = 160
scene.render.resolution_y = 90
scene.render.resolution_percentage = 100
scene.view_settings.view_transform = 'Standard'
scene.view_settings.look = 'None'
scene.view_settings.exposure = 0.0
scene.view_settings.gamma = 1.0
scene.render.image_settings.file_format = 'PNG'
scene.render.image_settings.color_mode = 'RGB'
scene.render.filepath = os.path.join(out, 'reference_cycles.png')
bpy.ops.render.render(write_still=True)
print('rendered', scene.render.filepath)
