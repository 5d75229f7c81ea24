# What Blender makes of glTF files, as one line 'GLTFCHECK {json}' per file, for tests/test_gltf_tools.py
# to judge: its armatures and their bones, the meshes bound to an armature (modifier and vertex groups),
# the actions, and how far the first action moves the right wrist from its first frame to its middle,
# as a share of the figure's height.  Debian's Blender 3.4, headless:
#   PYTHONPATH=/usr/lib/python3/dist-packages blender -b --factory-startup --python-use-system-env \
#       --python blender_check.py -- FILE.glb ...
import json
import sys

import numpy

numpy.bool = bool  # Blender 3.4's glTF importer still names numpy.bool, which numpy 1.24 removed
import bpy  # noqa: E402

HANDS = ("r_wrist", "r_radiocarpal")  # H-Anim 1.0's and 2.0's right wrist


def bound(meshes, armature):
    """The meshes an armature modifier ties to the armature, with a vertex group per bone they use."""
    return [m for m in meshes if any(md.type == "ARMATURE" and md.object == armature for md in m.modifiers)
            and m.vertex_groups]


def hand_travel(armature, meshes):
    """The right wrist's travel under the first action, first frame to middle, over the height (Z up)."""
    hand = next((armature.pose.bones[n] for n in HANDS if n in armature.pose.bones), None)
    if not bpy.data.actions or hand is None:
        return None, None
    if armature.animation_data is None:
        armature.animation_data_create()
    action = bpy.data.actions[0]
    armature.animation_data.action = action
    start, end = action.frame_range
    heads = []
    for frame in (start, (start + end) / 2):
        bpy.context.scene.frame_set(int(round(frame)))
        bpy.context.view_layer.update()
        heads.append((armature.matrix_world @ hand.head).copy())
    z = [(m.matrix_world @ v.co).z for m in meshes for v in m.data.vertices]
    height = max(z) - min(z)
    return (heads[1] - heads[0]).length / height, height


def check(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    out = {"file": path, "armatures": len(armatures), "meshes": len(meshes),
           "actions": [a.name for a in bpy.data.actions]}
    if len(armatures) == 1:
        armature = armatures[0]
        out["bones"] = [b.name for b in armature.data.bones]
        out["boundMeshes"] = len(bound(meshes, armature))
        out["handTravel"], out["height"] = hand_travel(armature, meshes)
    return out


for path in sys.argv[sys.argv.index("--") + 1:]:
    try:
        facts = check(path)
    except Exception as e:  # the importer's error is the finding
        facts = {"file": path, "error": f"{type(e).__name__}: {e}"}
    print("GLTFCHECK " + json.dumps(facts), flush=True)
