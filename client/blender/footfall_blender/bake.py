"""The bake, without UI: upload the ground, stream the feet of every frame, key the answers.

    level = upload_collection(client, "ground", bpy.data.collections["Ground"], depsgraph)
    report = bake(context, client, level, armature, legs, hips_bone="hips", settings=settings)

Stages (each its own function):
  1. upload_collection: the evaluated meshes of a collection (modifiers applied, world
     transforms applied, every object of its child collections too) as one level; each object's
     layer is its custom property `footfall_layer`, else that of the first collection holding it
     that has one, else 0.
  2. sample_action: every frame of the action, the animated world matrices of the feet, toes,
     IK targets, hips and root; read before anything is keyed (keys change the interpolation of
     the frames around them).
  3. correct_frames: one Session (one stream: foot locks and smoothing carry from frame to
     frame), each frame sent and answered in order, time_s = frame / fps.
  4. key_frames (only once every frame is answered: a failure before leaves the armature and
     its action untouched): per frame the hips offset by the pelvis offset, then for every leg the
     correction (answer blended by its weights) applied to the IK target bone, or to the foot bone
     when the leg has no target, keyed as location and rotation.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Optional, Sequence

import bpy
import grpc
import numpy as np
from mathutils import Matrix, Quaternion, Vector

import footfall

from . import frames

LAYER_PROPERTY = "footfall_layer"


@dataclasses.dataclass
class Leg:
    foot_bone: str  # the ankle joint is its head
    toe_bone: str = ""  # the toe base is its head; empty: the ankle algorithm
    ik_target_bone: str = ""  # keyed instead of the foot when given
    contact_property: str = ""  # custom property of the armature object: contact curve 0..1


@dataclasses.dataclass
class BakeReport:
    frames: int = 0
    keyed_bones: int = 0
    planted: int = 0  # feet answered with full position weight, over all frames
    errors: list = dataclasses.field(default_factory=list)
    level: Optional[footfall.LevelInfo] = None


def object_layer(obj: bpy.types.Object, root: bpy.types.Collection) -> int:
    """The object's footfall layer: its own custom property, else its collection's, else 0."""
    if LAYER_PROPERTY in obj.keys():
        return int(obj[LAYER_PROPERTY])
    stack = [root]
    while stack:  # the collections under `root`, parents first
        c = stack.pop(0)
        if obj.name in c.objects and LAYER_PROPERTY in c.keys():
            return int(c[LAYER_PROPERTY])
        stack.extend(c.children)
    if LAYER_PROPERTY in root.keys():
        return int(root[LAYER_PROPERTY])
    return 0


def collection_meshes(collection: bpy.types.Collection, depsgraph) -> list[footfall.Mesh]:
    """The evaluated triangles of every mesh-like object of `collection`, in world space,
    converted to footfall's canonical frame."""
    meshes = []
    for obj in collection.all_objects:
        if obj.type not in {"MESH", "CURVE", "SURFACE", "META", "FONT"}:
            continue
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        try:
            mesh.calc_loop_triangles()
            n_vertices, n_triangles = len(mesh.vertices), len(mesh.loop_triangles)
            if n_triangles == 0:
                continue
            co = np.empty(n_vertices * 3, np.float32)
            mesh.vertices.foreach_get("co", co)
            triangles = np.empty(n_triangles * 3, np.int32)
            mesh.loop_triangles.foreach_get("vertices", triangles)
        finally:
            evaluated.to_mesh_clear()
        world = np.array(evaluated.matrix_world, np.float64)
        points = co.reshape(-1, 3) @ world[:3, :3].T + world[:3, 3]
        if np.linalg.det(world[:3, :3]) < 0:  # mirrored: keep the triangles' front
            triangles = triangles.reshape(-1, 3)[:, ::-1].ravel()
        meshes.append(
            footfall.Mesh(
                frames.points_to_canonical(points),
                triangles.reshape(-1, 3).astype(np.uint32),
                object_layer(obj, collection),
                obj.name,
            )
        )
    return meshes


def upload_collection(
    client: footfall.Client, level_id: str, collection: bpy.types.Collection, depsgraph
) -> footfall.LevelInfo:
    meshes = collection_meshes(collection, depsgraph)
    if not meshes:
        raise footfall.FootfallError(
            grpc.StatusCode.INVALID_ARGUMENT,
            f"collection '{collection.name}' holds no mesh with triangles",
        )
    return client.upload_meshes(level_id, meshes)


@dataclasses.dataclass
class FrameSample:
    frame: int
    feet: list  # per leg: the foot bone's world matrix
    soles: list  # per leg: the sole's frame in world (frames.foot_basis)
    toes: list  # per leg: the toe bone head (world) or None
    targets: list  # per leg: the IK target bone's world matrix or None
    contacts: list  # per leg: the contact curve value or None
    hips: Optional[Matrix]
    root: Matrix


def _bone_world(armature: bpy.types.Object, name: str) -> Optional[Matrix]:
    if not name:
        return None
    pose_bone = armature.pose.bones.get(name)
    if pose_bone is None:
        raise KeyError(f"armature '{armature.name}' has no bone '{name}'")
    return armature.matrix_world @ pose_bone.matrix


def sole_frames(armature: bpy.types.Object, legs: Sequence[Leg]) -> list[Matrix]:
    """Per leg, the sole's frame in the foot bone's axes (from the rest pose)."""
    bones = armature.data.bones
    out = []
    for leg in legs:
        foot = bones.get(leg.foot_bone)
        if foot is None:
            raise KeyError(f"armature '{armature.name}' has no bone '{leg.foot_bone}'")
        toe = bones.get(leg.toe_bone) if leg.toe_bone else None
        out.append(
            frames.sole_basis_local(foot.matrix_local, None if toe is None else toe.head_local)
        )
    return out


def sample_action(
    scene: bpy.types.Scene,
    armature: bpy.types.Object,
    legs: Sequence[Leg],
    hips_bone: str,
    root_bone: str,
    frame_range: tuple[int, int],
) -> list[FrameSample]:
    samples = []
    local_soles = sole_frames(armature, legs)
    for f in range(frame_range[0], frame_range[1] + 1):
        scene.frame_set(f)
        feet, soles, toes, targets, contacts = [], [], [], [], []
        for leg, local in zip(legs, local_soles):
            feet.append(_bone_world(armature, leg.foot_bone).copy())
            soles.append(frames.foot_basis(feet[-1], local))
            toe = _bone_world(armature, leg.toe_bone)
            toes.append(None if toe is None else toe.translation.copy())
            target = _bone_world(armature, leg.ik_target_bone)
            targets.append(None if target is None else target.copy())
            prop = leg.contact_property
            contacts.append(float(armature[prop]) if prop and prop in armature.keys() else None)
        hips = _bone_world(armature, hips_bone)
        root = _bone_world(armature, root_bone) if root_bone else armature.matrix_world.copy()
        if not root_bone and hips is not None:
            # No root bone: the root is under the hips, on the armature's floor.
            root = Matrix.Translation(
                (hips.translation.x, hips.translation.y, armature.matrix_world.translation.z)
            )
        samples.append(
            FrameSample(
                f,
                feet,
                soles,
                toes,
                targets,
                contacts,
                None if hips is None else hips.copy(),
                root.copy(),
            )
        )
    return samples


def _poses(sample: FrameSample, velocity: Vector, character_id: int) -> footfall.PackedPoses:
    ankles, rotations, toes, weights = [], [], [], []
    for foot, sole, toe, contact in zip(sample.feet, sample.soles, sample.toes, sample.contacts):
        ankles.append(frames.vec_to_canonical(foot.translation))
        rotations.append(frames.rotation_to_canonical(sole))
        toes.append(frames.vec_to_canonical(toe) if toe is not None else (np.nan,) * 3)
        weights.append(np.nan if contact is None else min(1.0, max(0.0, contact)))
    # The root faces where the feet point (the solver flattens it; a rig's root bone axes say
    # nothing dependable about the character's front).
    forward = sum((sole.col[2] for sole in sample.soles), Vector((0.0, 0.0, 0.0)))
    root_rotation = frames.rotation_to_canonical(frames.level_basis(forward))
    return footfall.PackedPoses.make(
        [character_id],
        ankles,
        rotations,
        feet_per_character=len(ankles),
        toe_positions=toes,
        contact_weights=weights,
        root_positions=[frames.vec_to_canonical(sample.root.translation)],
        root_rotations=[root_rotation],
        root_velocities=[frames.vec_to_canonical(velocity)],
    )


def correct_frames(
    client: footfall.Client,
    level_id: str,
    samples: Sequence[FrameSample],
    fps: float,
    settings: Optional[footfall.SolverSettings],
    progress: Callable[[float], None] = lambda _: None,
    timeout_s: float = 10.0,
) -> list[footfall.PackedCorrections]:
    answers = []
    with client.open_session(level_id, settings=settings) as session:
        for i, sample in enumerate(samples):
            a = samples[max(0, i - 1)].root.translation
            b = samples[min(len(samples) - 1, i + 1)].root.translation
            span = (min(len(samples) - 1, i + 1) - max(0, i - 1)) / fps
            velocity = (b - a) / span if span > 0 else Vector((0, 0, 0))
            answers.append(
                session.correct(
                    _poses(sample, velocity, 1), timeout_s=timeout_s, time_s=sample.frame / fps
                )
            )
            progress((i + 1) / len(samples))
    return answers


def _key(armature: bpy.types.Object, name: str, world: Matrix, frame: int) -> None:
    pose_bone = armature.pose.bones[name]
    pose_bone.matrix = armature.matrix_world.inverted() @ world
    pose_bone.keyframe_insert("location", frame=frame, group=name)
    mode = pose_bone.rotation_mode
    path = {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}.get(
        mode, "rotation_euler"
    )
    pose_bone.keyframe_insert(path, frame=frame, group=name)


def corrected_foot(
    foot: Matrix, basis: Matrix, answer: footfall.PackedCorrections, index: int
) -> Matrix:
    """The foot's world matrix after the correction, blended by the answer's weights. basis:
    the animated sole's frame (what was sent as the ankle rotation)."""
    ankle = foot.translation
    target_basis = frames.rotation_to_blender(answer.ik_rotation[index])
    delta = (target_basis @ basis.transposed()).to_quaternion()
    w_rot = float(answer.rotation_weight[index])
    w_pos = float(answer.position_weight[index])
    delta = Quaternion().slerp(delta, w_rot)  # identity at weight 0
    position = ankle.lerp(frames.vec_to_blender(answer.ik_position[index]), w_pos)
    loc, rot, scale = foot.decompose()
    return Matrix.LocRotScale(position, delta.to_matrix() @ rot.to_matrix(), scale)


def key_frames(
    context: bpy.types.Context,
    armature: bpy.types.Object,
    legs: Sequence[Leg],
    hips_bone: str,
    samples: Sequence[FrameSample],
    answers: Sequence[footfall.PackedCorrections],
    progress: Callable[[float], None] = lambda _: None,
) -> int:
    scene = context.scene
    keyed = 0
    for n, (sample, answer) in enumerate(zip(samples, answers)):
        scene.frame_set(sample.frame)
        if hips_bone and sample.hips is not None:
            offset = frames.vec_to_blender(answer.pelvis_offsets[0])
            _key(armature, hips_bone, Matrix.Translation(offset) @ sample.hips, sample.frame)
            keyed += 1
            context.view_layer.update()  # children of the hips see its new pose
        if answer.errors:  # the character was not solved: its feet stay as animated
            continue
        for i, leg in enumerate(legs):
            new_foot = corrected_foot(sample.feet[i], sample.soles[i], answer, i)
            if leg.ik_target_bone and sample.targets[i] is not None:
                correction = new_foot @ sample.feet[i].inverted()
                _key(armature, leg.ik_target_bone, correction @ sample.targets[i], sample.frame)
            else:
                _key(armature, leg.foot_bone, new_foot, sample.frame)
            keyed += 1
        progress((n + 1) / len(samples))
    return keyed


def bake(
    context: bpy.types.Context,
    client: footfall.Client,
    level_id: str,
    armature: bpy.types.Object,
    legs: Sequence[Leg],
    *,
    hips_bone: str = "",
    root_bone: str = "",
    settings: Optional[footfall.SolverSettings] = None,
    frame_range: Optional[tuple[int, int]] = None,
    keep_original_action: bool = True,
    progress: Callable[[float], None] = lambda _: None,
) -> BakeReport:
    """Streams every frame of the armature's action and keys the answers (stages 2 to 4).
    With keep_original_action the keys go into a copy of the action ("<name>.footfall")."""
    scene = context.scene
    anim = armature.animation_data
    if anim is None or anim.action is None:
        raise ValueError(f"armature '{armature.name}' has no action to bake")
    if frame_range is None:
        start, end = anim.action.frame_range
        frame_range = (int(round(start)), int(round(end)))
    fps = scene.render.fps / scene.render.fps_base
    current = scene.frame_current
    samples = sample_action(scene, armature, legs, hips_bone, root_bone, frame_range)
    try:
        answers = correct_frames(
            client, level_id, samples, fps, settings, lambda t: progress(0.5 * t)
        )
    finally:
        scene.frame_set(current)
    # Every frame is answered: only now is anything changed (a server that goes away mid-bake
    # leaves the armature and its action as they were).
    if keep_original_action:
        baked = anim.action.copy()
        baked.name = anim.action.name + ".footfall"
        anim.action = baked
    keyed = key_frames(
        context, armature, legs, hips_bone, samples, answers, lambda t: progress(0.5 + 0.5 * t)
    )
    scene.frame_set(current)
    report = BakeReport(frames=len(samples), keyed_bones=keyed)
    for answer in answers:
        report.planted += int((answer.position_weight >= 0.999).sum())
        report.errors.extend(answer.errors.values())
    return report
