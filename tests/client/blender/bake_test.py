"""Headless test of the Blender add-on against a real footfall-server:

    blender -b --factory-startup --python-exit-code 1 --python bake_test.py -- \
        --zip build/blender/footfall_blender.zip --server build/bin/footfall-server --tmp DIR

Installs the add-on from its zip, generates a ground (a plane, a 10 degree slope given by its
object transform, a landing and four steps) and a walking armature whose feet were animated for
flat ground (the root climbs the terrain as a ramp, the planted feet sit at the root's height),
runs "Bake Foot Placement", then checks with Blender's own BVHTree.ray_cast that on every planted
frame each foot's sole is within 1 cm of the ground mesh (and was not, for many of them, before).
"""

from __future__ import annotations

import argparse
import math
import pathlib
import re
import subprocess
import sys
import time
import traceback

import bpy
from mathutils import Matrix, Vector
from mathutils.bvhtree import BVHTree

FPS = 24
SPEED_MPS = 1.2  # root speed along +X
CYCLE_S = 1.0  # one foot's step cycle
STANCE = 0.6  # fraction of the cycle on the ground
LIFT_M = 0.12
ANKLE_M = 0.08  # ankle above the sole (the solver's foot_height_m)
TOE_M = 0.03  # toe base above the sole
SLOPE_DEG = 10.0
RISE = 3.0 * math.tan(math.radians(SLOPE_DEG))  # the slope's top, x = 6
STEP_RISE_M = 0.12
# Steps as deep as the walk's plants are apart (0.6 m), their noses 0.2 m behind the ankles, so
# every plant lands on a tread. (A foot straddling a nose is planted by the toes algorithm on its
# ball, on the upper tread, with the heel over the edge: flat, not sunk, but this check's sole
# point under the ankle would then be over the lower tread.)
STEP_DEPTH_M = 0.6
STEPS_X0 = 6.76
DURATION_S = 9.0
TOLERANCE_M = 0.01


def fail(message: str) -> None:
    raise AssertionError(message)


# ---- the ground ----------------------------------------------------------------------------------


def mesh_object(name: str, vertices, faces, collection) -> bpy.types.Object:
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([Vector(v) for v in vertices], [], faces)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    collection.objects.link(obj)
    return obj


def quad(x0, x1, z, y0=-1.5, y1=1.5):
    return [(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)], [(0, 1, 2, 3)]


def ground_height(x: float) -> float:
    """The terrain under x (what the generated meshes are)."""
    if x < 3.0:
        return 0.0
    if x < 6.0:
        return (x - 3.0) * math.tan(math.radians(SLOPE_DEG))
    if x < STEPS_X0:
        return RISE
    k = min(3, int((x - STEPS_X0) // STEP_DEPTH_M))
    return RISE + STEP_RISE_M * (k + 1)


def root_height(x: float) -> float:
    """The animation's floor: the slope, then a ramp over the step noses (the body's path on
    stairs, as the seed's fake stairs): the planted feet are authored at this height, 4 cm above
    the treads there, 0 to 2 cm below on the landing."""
    if x < STEPS_X0 - STEP_DEPTH_M:
        return ground_height(x)
    rise = STEP_RISE_M * (x - (STEPS_X0 - STEP_DEPTH_M)) / STEP_DEPTH_M
    return RISE + min(rise, 4 * STEP_RISE_M)


def build_ground() -> bpy.types.Collection:
    ground = bpy.data.collections.new("Ground")
    bpy.context.scene.collection.children.link(ground)
    mesh_object("plane", *quad(-1.0, 3.0, 0.0), ground)
    # The slope: a flat quad in its own space, tilted and placed by its object transform (the
    # upload must apply it). Layer 1 from the object's custom property.
    length = 3.0 / math.cos(math.radians(SLOPE_DEG))
    slope = mesh_object("slope", *quad(0.0, length, 0.0), ground)
    slope.location = (3.0, 0.0, 0.0)
    slope.rotation_euler = (0.0, -math.radians(SLOPE_DEG), 0.0)
    slope["footfall_layer"] = 1
    mesh_object("landing", *quad(6.0, STEPS_X0, RISE), ground)
    # Four steps (treads and risers) in a child collection whose custom property says layer 2.
    steps = bpy.data.collections.new("Steps")
    ground.children.link(steps)
    steps["footfall_layer"] = 2
    vertices, faces = [], []
    for k in range(4):
        x0 = STEPS_X0 + STEP_DEPTH_M * k
        x1 = x0 + (STEP_DEPTH_M if k < 3 else 3.0)  # the top step runs on past the walk's end
        z0 = RISE + STEP_RISE_M * k
        z1 = z0 + STEP_RISE_M
        base = len(vertices)
        vertices += [
            (x0, -1.5, z0),
            (x0, 1.5, z0),
            (x0, 1.5, z1),
            (x0, -1.5, z1),
            (x1, -1.5, z1),
            (x1, 1.5, z1),
        ]
        faces += [(base, base + 1, base + 2, base + 3), (base + 3, base + 2, base + 5, base + 4)]
    mesh_object("steps", vertices, faces, steps)
    return ground


def ground_bvh(ground: bpy.types.Collection) -> BVHTree:
    depsgraph = bpy.context.evaluated_depsgraph_get()
    vertices, polygons = [], []
    for obj in ground.all_objects:
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        base = len(vertices)
        vertices += [evaluated.matrix_world @ v.co for v in mesh.vertices]
        polygons += [[base + i for i in p.vertices] for p in mesh.polygons]
        evaluated.to_mesh_clear()
    return BVHTree.FromPolygons(vertices, polygons)


# ---- the walking armature ------------------------------------------------------------------------


def foot_track(phase: float, t: float):
    """(x, z, planted) of one ankle at time t for a foot whose cycle starts at `phase` s."""
    u = (t - phase) / CYCLE_S
    n = math.floor(u)
    s = u - n
    plant_x = lambda i: SPEED_MPS * (phase + i * CYCLE_S) + 0.36
    if s < STANCE:
        x = plant_x(n)
        return x, root_height(x) + ANKLE_M, True
    w = (s - STANCE) / (1.0 - STANCE)
    a, b = plant_x(n), plant_x(n + 1)
    x = a + (b - a) * w
    z = (
        root_height(a)
        + (root_height(b) - root_height(a)) * w
        + ANKLE_M
        + LIFT_M * math.sin(math.pi * w)
    )
    return x, z, False


def build_armature():
    data = bpy.data.armatures.new("Walker")
    rig = bpy.data.objects.new("Walker", data)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    eb = data.edit_bones
    root = eb.new("root")
    root.head, root.tail = (0, 0, 0), (0, 0.3, 0)
    hips = eb.new("hips")
    hips.head, hips.tail, hips.parent = (0, 0, 0.9), (0, 0, 1.05), root
    for side, y in (("L", 0.1), ("R", -0.1)):
        foot = eb.new(f"foot.{side}")
        foot.head, foot.tail = (0, y, ANKLE_M), (0.13, y, TOE_M)
        toe = eb.new(f"toe.{side}")
        toe.head, toe.tail, toe.parent, toe.use_connect = (
            (0.13, y, TOE_M),
            (0.19, y, TOE_M),
            foot,
            True,
        )
    # The right foot follows an IK-goal-like target bone (what the bake keys for that leg); the
    # left foot is keyed itself.
    target = eb.new("target.R")
    target.head, target.tail = eb["foot.R"].head.copy(), eb["foot.R"].tail.copy()
    bpy.ops.object.mode_set(mode="OBJECT")
    follow = rig.pose.bones["foot.R"].constraints.new("COPY_TRANSFORMS")
    follow.target, follow.subtarget = rig, "target.R"
    scene = bpy.context.scene
    scene.render.fps = FPS
    frames = int(DURATION_S * FPS)
    scene.frame_start, scene.frame_end = 1, frames
    planted = {"L": {}, "R": {}}
    rest = {b.name: b.matrix_local.copy() for b in data.bones}
    for f in range(1, frames + 1):
        t = (f - 1) / FPS
        x = SPEED_MPS * t
        root_pb = rig.pose.bones["root"]
        root_pb.matrix = Matrix.Translation((x, 0, root_height(x))) @ rest["root"]
        root_pb.keyframe_insert("location", frame=f)
        bpy.context.view_layer.update()
        for side, y, phase in (("L", 0.1, 0.0), ("R", -0.1, CYCLE_S / 2)):
            fx, fz, down = foot_track(phase, t)
            animated = "foot.L" if side == "L" else "target.R"
            pb = rig.pose.bones[animated]
            pb.matrix = (
                Matrix.Translation((fx, y, fz))
                @ Matrix.Translation((0, -y, -ANKLE_M))
                @ rest[animated]
            )
            pb.keyframe_insert("location", frame=f)
            rig[f"contact_{side}"] = 1.0 if down else 0.0
            rig.keyframe_insert(f'["contact_{side}"]', frame=f)
            if down:
                planted[side][f] = fx
    return rig, planted


# ---- the checks ----------------------------------------------------------------------------------


def sole_errors(rig, bvh, planted):
    """Per planted foot and frame: the vertical gap between the ground and the sole under the
    ankle and under the toe base (meters; positive = above the ground). The sole's up is world +Z
    in the rest pose (the foot stands flat), turned with the foot bone."""
    errors = []
    scene = bpy.context.scene
    for side in ("L", "R"):
        rest = rig.data.bones[f"foot.{side}"].matrix_local.to_3x3()
        for f, _ in sorted(planted[side].items()):
            scene.frame_set(f)
            foot = rig.matrix_world @ rig.pose.bones[f"foot.{side}"].matrix
            toe = (rig.matrix_world @ rig.pose.bones[f"toe.{side}"].matrix).translation
            ankle = foot.translation
            up = (foot.to_3x3().normalized() @ rest.inverted()) @ Vector((0, 0, 1))
            gaps = []
            for joint, height in ((ankle, ANKLE_M), (toe, TOE_M)):
                sole = joint - up * height
                hit, _normal, _index, distance = bvh.ray_cast(
                    sole + Vector((0, 0, 0.5)), Vector((0, 0, -1)), 2.0
                )
                gaps.append(math.inf if hit is None else distance - 0.5)
            errors.append((side, f, ankle.x, gaps))
    return errors


def start_server(binary: str, tmp: pathlib.Path):
    log = tmp / "server.log"
    with open(log, "w") as out:
        process = subprocess.Popen(
            [
                binary,
                "--listen",
                "127.0.0.1:0",
                "--no-demo",
                "--threads",
                "2",
                "--asset-root",
                str(tmp),
            ],
            stdout=out,
            stderr=subprocess.STDOUT,
        )
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        match = re.search(r"listening on (\S+)\n", log.read_text())
        if match:
            return process, match.group(1)
        if process.poll() is not None:
            break
        time.sleep(0.02)
    fail(f"footfall-server did not start: {log.read_text()}")


def main(args) -> None:
    tmp = pathlib.Path(args.tmp)
    tmp.mkdir(parents=True, exist_ok=True)
    process, address = start_server(args.server, tmp)
    try:
        run(args, address)
    finally:
        process.kill()
        process.wait()


def run(args, address: str) -> None:
    # The add-on, installed from the zip the build made, as a user would.
    bpy.ops.preferences.addon_install(filepath=args.zip, overwrite=True)
    bpy.ops.preferences.addon_enable(module="footfall_blender")
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    ground = build_ground()
    bvh = ground_bvh(ground)
    rig, planted = build_armature()
    planted_count = sum(len(v) for v in planted.values())

    before = sole_errors(rig, bvh, planted)
    off_before = sum(1 for *_, gaps in before if max(abs(g) for g in gaps) > TOLERANCE_M)
    print(f"bake_test: {planted_count} planted feet, {off_before} off by more than 1 cm before")
    if off_before < planted_count // 4:
        fail(f"the walk is too easy: only {off_before} of {planted_count} planted feet are off")

    s = bpy.context.scene.footfall
    s.server = "127.0.0.1:1"  # nobody there: the bake is cancelled, nothing is keyed
    s.ground, s.armature, s.hips_bone, s.root_bone, s.level_id = ground, rig, "hips", "root", "walk"
    for side in ("L", "R"):
        leg = s.legs.add()
        leg.foot_bone, leg.toe_bone, leg.contact_property = (
            f"foot.{side}",
            f"toe.{side}",
            f"contact_{side}",
        )
        leg.ik_target_bone = "target.R" if side == "R" else ""
    action = rig.animation_data.action
    try:  # an operator called from Python raises what it reports as an error
        result = bpy.ops.footfall.bake_foot_placement()
    except RuntimeError as e:
        result = str(e)
    if (
        "UNAVAILABLE: no footfall server at 127.0.0.1:1" not in str(result)
        or rig.animation_data.action != action
    ):
        fail(f"with no server the bake must be cancelled, say why, and leave the action: {result}")

    s.server = address
    started = time.monotonic()
    result = bpy.ops.footfall.bake_foot_placement()
    print(f"bake_test: bake {result} in {time.monotonic() - started:.2f} s")
    if result != {"FINISHED"}:
        fail(f"bake failed: {result}")
    if rig.animation_data.action.name != action.name + ".footfall":
        fail(f"the keys must go to a copy of the action, not {rig.animation_data.action.name}")

    # The level holds what the collection held: plane and landing on layer 0, the slope on layer
    # 1 from its object property, 4 treads and 4 risers on layer 2 from the Steps collection.
    import footfall

    info = {l.level_id: l for l in footfall.Client(address).list_levels()}["walk"]
    counts = info.layer_triangle_counts.tolist()[:3]
    if counts != [4, 2, 16] or abs(info.bounds_max[1] - (RISE + 4 * STEP_RISE_M)) > 1e-4:
        fail(f"uploaded level: layers {counts}, bounds {info.bounds_min} .. {info.bounds_max}")

    after = sole_errors(rig, bvh, planted)
    worst = max(after, key=lambda e: max(abs(g) for g in e[3]))
    bad = [e for e in after if max(abs(g) for g in e[3]) > TOLERANCE_M]
    sinking = [e for e in after if min(e[3]) < -TOLERANCE_M]
    print(
        f"bake_test: after the bake {len(bad)} of {len(after)} planted feet off by more than 1 cm, "
        f"worst {worst[0]} frame {worst[1]} x={worst[2]:.2f} gaps {worst[3]}"
    )
    for e in bad[:10]:
        print("  off:", e)
    import os

    if os.environ.get("FOOTFALL_BAKE_DEBUG"):
        for e in after:
            print("  gaps:", e[0], e[1], round(e[2], 3), [round(g, 4) for g in e[3]])
    if bad or sinking:
        fail(f"{len(bad)} planted feet off the ground, {len(sinking)} below it")
    scene = bpy.context.scene
    offsets = []
    for f in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(f)
        offsets.append(
            (rig.matrix_world @ rig.pose.bones["hips"].matrix).translation.z
            - (rig.matrix_world @ rig.pose.bones["root"].matrix).translation.z
            - 0.9
        )
    print(f"bake_test: hips offset from {min(offsets):.3f} to {max(offsets):.3f} m")
    if min(offsets) > -0.005 or max(offsets) > 1e-4:
        fail("the hips must be keyed down (never up) where a planted foot needs it")
    bpy.ops.preferences.addon_disable(module="footfall_blender")
    if hasattr(bpy.types.Scene, "footfall"):
        fail("unregister must remove scene.footfall")
    print("bake_test: PASSED")


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser()
    parser.add_argument("--zip", required=True)
    parser.add_argument("--server", required=True)
    parser.add_argument("--tmp", required=True)
    try:
        main(parser.parse_args(argv))
    except Exception:
        traceback.print_exc()
        sys.exit(1)
