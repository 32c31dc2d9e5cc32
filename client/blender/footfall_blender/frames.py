"""Blender's frame <-> footfall's canonical frame.

Blender: right-handed, +Z up, meters (at unit scale 1). footfall: right-handed, +Y up, meters.
canonical = (x, z, -y): a proper rotation (-90 degrees about X), so triangle winding and
handedness are kept. A foot's canonical frame: +Z forward (heel to toe, along the sole), +Y up
(out of the sole), +X = up x forward; sole_basis_local finds it in a foot bone's axes.
"""

from __future__ import annotations

import numpy as np
from mathutils import Matrix, Quaternion, Vector

# canonical = TO_CANONICAL @ blender
TO_CANONICAL = Matrix(((1, 0, 0), (0, 0, 1), (0, -1, 0)))
TO_BLENDER = TO_CANONICAL.transposed()
_NP_TO_CANONICAL = np.array(TO_CANONICAL, dtype=np.float64)


def points_to_canonical(points: np.ndarray) -> np.ndarray:
    """(N, 3) Blender world points -> (N, 3) canonical, float32."""
    return (np.asarray(points, np.float64) @ _NP_TO_CANONICAL.T).astype(np.float32)


def vec_to_canonical(v: Vector) -> tuple[float, float, float]:
    c = TO_CANONICAL @ Vector(v)
    return (c.x, c.y, c.z)


def vec_to_blender(xyz) -> Vector:
    return TO_BLENDER @ Vector((float(xyz[0]), float(xyz[1]), float(xyz[2])))


def sole_basis_local(bone_rest: Matrix, toe_rest: Vector | None) -> Matrix:
    """The sole's frame in the foot bone's own axes. The rest pose is taken to stand on level
    ground (as rigs are built): there the sole's up is the armature's +Z and its forward the
    ankle-to-toe direction (the bone's Y axis without a toe bone) made level. bone_rest: the
    foot bone's matrix_local (armature space); toe_rest: the toe bone's head_local."""
    rot = bone_rest.to_3x3().normalized()
    head = bone_rest.translation
    forward = (toe_rest - head) if toe_rest is not None else rot.col[1].copy()
    forward.z = 0.0
    if forward.length < 1e-6:  # a foot bone pointing straight down: its Z axis, made level
        forward = rot.col[2].copy()
        forward.z = 0.0
    forward = forward.normalized()
    up = Vector((0.0, 0.0, 1.0))
    left = up.cross(forward).normalized()
    basis = Matrix((left, up, forward)).transposed()  # columns: canonical foot X, Y, Z
    return rot.transposed() @ basis


def foot_basis(bone_world: Matrix, sole_local: Matrix) -> Matrix:
    """The sole's frame in Blender world coordinates (columns: the canonical foot axes X = up x
    forward, Y = up, Z = forward) for a foot bone posed at bone_world."""
    return bone_world.to_3x3().normalized() @ sole_local


def rotation_to_canonical(basis_blender: Matrix) -> tuple[float, float, float, float]:
    """A frame given by its axes in Blender world (columns: the frame's canonical X, Y, Z, as
    foot_basis returns) -> the canonical quaternion x, y, z, w that turns those axes into place
    in the canonical world. Only the world side changes frame: the local axes already are
    footfall's (X = up x forward, Y = up, Z = forward)."""
    q = (TO_CANONICAL @ basis_blender).to_quaternion().normalized()
    return (q.x, q.y, q.z, q.w)


def rotation_to_blender(xyzw) -> Matrix:
    """Canonical quaternion x, y, z, w -> the frame's axes in Blender world (3x3, columns X, Y, Z
    as foot_basis): the inverse of rotation_to_canonical."""
    q = Quaternion((float(xyzw[3]), float(xyzw[0]), float(xyzw[1]), float(xyzw[2]))).normalized()
    return TO_BLENDER @ q.to_matrix()


def level_basis(forward: Vector) -> Matrix:
    """A frame with up = +Z and forward = `forward` made level (columns X, Y, Z as foot_basis);
    the character's root when it faces `forward`."""
    f = Vector((forward.x, forward.y, 0.0))
    f = f.normalized() if f.length > 1e-6 else Vector((0.0, -1.0, 0.0))  # Blender's front: -Y
    up = Vector((0.0, 0.0, 1.0))
    return Matrix((up.cross(f).normalized(), up, f)).transposed()
