# Imports a .glb or .bvh into an empty Blender scene and prints, for every bone at the given
# frames, its world rotation relative to its rest orientation (w x y z) and its head position in
# world space, as CSV on stdout between BEGIN/END lines. Run as
#   blender -b --factory-startup --python pose_dump.py -- KIND FILE FRAMES FPS
# KIND is glb or bvh; FRAMES are 0-based take frame indices, comma-separated; FPS the take's
# frame rate (integer). Used by monocap-testkit (src/blender.rs).
#
# Why "relative to rest": Blender's bones point along their own Y axis towards a child, so a
# bone's matrix is joint frame × a constant correction C. pose_world × rest_world⁻¹ =
# (R(t)·C)·(R(rest)·C)⁻¹ = R(t)·R(rest)⁻¹, the joint's world rotation away from rest, whatever C
# the importer chose; monocap's rest rotation is the identity, so this is monocap's world
# rotation, expressed in Blender's Z-up axes.
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
kind, path, frames_csv, fps = argv[0], argv[1], argv[2], int(argv[3])
frames = [int(f) for f in frames_csv.split(",")]

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = fps
scene.render.fps_base = 1.0
if kind == "glb":
    # Blender 3.4's glTF importer uses np.bool, which NumPy 1.24 (Debian 12's) removed; it was
    # an alias of the built-in bool, so restoring the alias is exact.
    import numpy

    if "bool" not in numpy.__dict__:
        numpy.bool = bool
    bpy.ops.import_scene.gltf(filepath=path)
    # The importer keys time t at frame t·fps, measured from frame 0 here (checked below).
    offset = 0
elif kind == "bvh":
    # Blender 3.4's BVH importer opens files with mode 'rU', which Python 3.11 rejects; 'U'
    # has meant nothing since Python 3.0, so dropping it is exact.
    import builtins

    from io_anim_bvh import import_bvh

    import_bvh.open = lambda f, mode="r", *a, **k: builtins.open(f, mode.replace("U", ""), *a, **k)
    bpy.ops.import_anim.bvh(filepath=path, rotate_mode="NATIVE", axis_forward="-Z",
                            axis_up="Y", frame_start=1, use_fps_scale=False)
    offset = 1
else:
    raise SystemExit("unknown kind " + kind)

arm = next(o for o in scene.objects if o.type == "ARMATURE")
action = arm.animation_data.action if arm.animation_data else None
print("ACTION_RANGE", tuple(action.frame_range) if action else None)
print("BEGIN")
print("frame,bone,qw,qx,qy,qz,hx,hy,hz")
for f in frames:
    scene.frame_set(f + offset)
    bpy.context.view_layer.update()
    for pb in arm.pose.bones:
        world = arm.matrix_world @ pb.matrix
        rest = arm.matrix_world @ pb.bone.matrix_local
        rel = (world.to_3x3().normalized() @ rest.to_3x3().normalized().inverted()).to_quaternion()
        head = arm.matrix_world @ pb.head
        print(f"{f},{pb.name},{rel.w:.7f},{rel.x:.7f},{rel.y:.7f},{rel.z:.7f},"
              f"{head.x:.7f},{head.y:.7f},{head.z:.7f}")
print("END")
