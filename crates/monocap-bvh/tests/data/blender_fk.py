# Imports a BVH in Blender (per-joint Euler orders honoured, no axis change) and prints the
# world position of every joint origin for the given 0-based frames.
import bpy, sys
argv = sys.argv[sys.argv.index("--") + 1:]
src, out, frames = argv[0], argv[1], [int(x) for x in argv[2].split(",")]
bpy.ops.wm.read_factory_settings(use_empty=True)
# Blender 3.4's importer opens with mode 'rU', which this Python no longer accepts.
import builtins
from io_anim_bvh import import_bvh
import_bvh.open = lambda f, mode="r", *a, **k: builtins.open(f, mode.replace("U", ""), *a, **k)
bpy.ops.import_anim.bvh(filepath=src, axis_forward='Y', axis_up='Z', global_scale=1.0,
                        rotate_mode='NATIVE', use_fps_scale=False, update_scene_duration=True,
                        frame_start=1)
obj = [o for o in bpy.context.scene.objects if o.type == 'ARMATURE'][0]
scene = bpy.context.scene
with open(out, "w") as fh:
    fh.write("frame,joint,x,y,z\n")
    for f in frames:
        scene.frame_set(f + 1)
        bpy.context.view_layer.update()
        for pb in obj.pose.bones:
            p = obj.matrix_world @ pb.head
            fh.write(f"{f},{pb.name},{p.x:.6f},{p.y:.6f},{p.z:.6f}\n")
