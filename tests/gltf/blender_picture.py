# The README's picture of a glTF output in Blender: the file imported, its first action played to
# the middle (the salute), framed from the front and a little to its right, rendered with Cycles on
# the CPU.  Debian's Blender 3.4, headless:
#   PYTHONPATH=/usr/lib/python3/dist-packages blender -b --factory-startup --python-use-system-env \
#       --python tests/gltf/blender_picture.py -- FIGURE.glb PICTURE.png
import math
import sys

import numpy

numpy.bool = bool  # Blender 3.4's glTF importer still names numpy.bool, which numpy 1.24 removed
import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

SIZE = (500, 640)  # pixels
SAMPLES = 96  # Cycles samples per pixel (Debian builds Blender without its denoiser)
MARGIN = 1.15  # the figure's height and this much more fills the picture's height
VIEW = (0.35, -1.0, 0.12)  # where the camera looks from: in front (-Y, Blender's after import), a little right and above
BACKGROUND = (0.92, 0.93, 0.95, 1.0)  # the X3D output's sky


def posed_at_middle():
    armature = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    if bpy.data.actions:
        armature.animation_data.action = bpy.data.actions[0]
        start, end = bpy.data.actions[0].frame_range
        bpy.context.scene.frame_set(int(round((start + end) / 2)))
    bpy.context.view_layer.update()


def figure_box():
    points = []
    for mesh in (o for o in bpy.data.objects if o.type == "MESH"):
        evaluated = mesh.evaluated_get(bpy.context.evaluated_depsgraph_get())
        points += [evaluated.matrix_world @ v.co for v in evaluated.to_mesh().vertices]
    low = Vector([min(p[k] for p in points) for k in range(3)])
    high = Vector([max(p[k] for p in points) for k in range(3)])
    return low, high


def camera_and_lights(low, high):
    scene = bpy.context.scene
    centre, height = (low + high) / 2, high.z - low.z
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(camera)
    scene.camera = camera
    camera.data.sensor_fit = "VERTICAL"
    fov = camera.data.angle_y
    distance = MARGIN * height / 2 / math.tan(fov / 2)
    camera.location = centre + Vector(VIEW).normalized() * distance
    camera.rotation_euler = (centre - camera.location).to_track_quat("-Z", "Y").to_euler()
    for name, offset, energy in (("key", (-2.0, -3.0, 3.0), 250.0), ("fill", (3.0, -2.0, 1.0), 60.0)):
        light = bpy.data.objects.new(name, bpy.data.lights.new(name, "AREA"))
        light.data.energy, light.data.size = energy, 2.0
        light.location = centre + Vector(offset)
        light.rotation_euler = (centre - light.location).to_track_quat("-Z", "Y").to_euler()
        scene.collection.objects.link(light)


def render(target):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = SAMPLES
    scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = SIZE
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.compression = 100
    world = bpy.data.worlds.new("world")
    scene.world = world
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs[0].default_value = BACKGROUND
    scene.view_settings.view_transform = "Standard"
    scene.render.filepath = target
    bpy.ops.render.render(write_still=True)


source, target = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=source)
posed_at_middle()
camera_and_lights(*figure_box())
render(target)
