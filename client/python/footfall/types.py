"""Plain values of the footfall API, numpy arrays where there are many of them.

Frame and units, everywhere in this package: the canonical frame of the service, right-handed,
+Y up, meters, seconds (glTF's frame); quaternions unit length, Hamilton, stored x, y, z, w;
world space unless a name says otherwise. A foot's forward is its local +Z and its up its local
+Y. Engines with other frames convert before calling (the Blender add-on converts Z-up).
"""

from __future__ import annotations

import dataclasses
import enum
from typing import Optional

import numpy as np

from . import _wire
from ._errors import invalid
from .v1 import level_pb2, placement_pb2, types_pb2


class Algorithm(enum.IntEnum):
    """SolverSettings.algorithm (types.proto)."""

    UNSPECIFIED = 0  # server default: toes when a toe position is given, else ankle
    ANKLE = 1  # one ray under the ankle (seed III-B)
    TOES = 2  # ray under the toe base, ankle reconstructed from it (seed III-C)


@dataclasses.dataclass
class SolverSettings:
    """Solver settings; None keeps the value from the level below (server defaults < a stream's
    sticky settings < a frame's). Ranges and defaults: proto/footfall/v1/types.proto (the server
    refuses out-of-range values with INVALID_ARGUMENT naming the field). Always meters, seconds,
    degrees and hertz. Every field of the proto's SolverSettings is here, by the same name."""

    algorithm: Optional[Algorithm] = None
    foot_height_m: Optional[float] = None  # ankle above the sole, m [0, 0.5]
    toe_height_m: Optional[float] = None  # toe base above the sole, m [0, 0.5]
    ray_start_above_m: Optional[float] = None  # m (0, 5]
    ray_length_below_m: Optional[float] = None  # m (0, 5]
    ik_layer_mask: Optional[int] = None  # bit i = layer i: layers the foot rays see
    foot_lock: Optional[bool] = None  # pin planted feet (stream only)
    body_layer_mask: Optional[int] = None  # layers the root / body probe sees
    probe_count: Optional[int] = None  # rays per foot: 1, 3 or 5
    probe_heel_offset_m: Optional[float] = None
    probe_ball_offset_m: Optional[float] = None
    probe_side_offset_m: Optional[float] = None
    max_foot_angle_deg: Optional[float] = None  # deg [0, 89]
    smoothing_hz: Optional[float] = None  # Hz, 0 = off
    lock_release_distance_m: Optional[float] = None  # m (0, 2]
    lock_blend_time_s: Optional[float] = None  # s [0, 2]
    pelvis: Optional[bool] = None
    pelvis_max_offset_m: Optional[float] = None  # m [0, 1]
    pelvis_max_speed_mps: Optional[float] = None  # m/s (0, 20]
    step_min_height_m: Optional[float] = None
    step_max_height_m: Optional[float] = None
    plant_prediction: Optional[bool] = None
    contact_height_m: Optional[float] = None
    contact_release_height_m: Optional[float] = None
    contact_speed_mps: Optional[float] = None
    contact_release_speed_mps: Optional[float] = None
    capsule_radius_m: Optional[float] = None  # m (0, 2]
    step_look_ahead_s: Optional[float] = None  # s [0, 2]
    leg_length_m: Optional[float] = None  # hip to sole, m (0, 3]
    planted_max_speed_mps: Optional[float] = None  # m/s (0, 20]

    def to_proto(self) -> types_pb2.SolverSettings:
        proto = types_pb2.SolverSettings()
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if value is not None:
                setattr(proto, field.name, int(value) if field.name == "algorithm" else value)
        return proto


@dataclasses.dataclass
class LevelInfo:
    """A committed level (LevelInfo of level.proto). Bounds in the canonical frame, meters."""

    level_id: str
    version: int  # 1, +1 on every reload or replace of the same id
    triangle_count: int
    vertex_count: int
    bounds_min: np.ndarray  # (3,) float32
    bounds_max: np.ndarray  # (3,) float32
    memory_bytes: int
    build_ms: float
    layer_triangle_counts: np.ndarray  # (32,) uint64: entry i = triangles on layer i

    @staticmethod
    def from_proto(p: level_pb2.LevelInfo) -> "LevelInfo":
        return LevelInfo(
            level_id=p.level_id,
            version=p.version,
            triangle_count=p.triangle_count,
            vertex_count=p.vertex_count,
            bounds_min=np.array([p.bounds_min.x, p.bounds_min.y, p.bounds_min.z], np.float32),
            bounds_max=np.array([p.bounds_max.x, p.bounds_max.y, p.bounds_max.z], np.float32),
            memory_bytes=p.memory_bytes,
            build_ms=p.build_ms,
            layer_triangle_counts=np.array(p.layer_triangle_counts, dtype=np.uint64),
        )


@dataclasses.dataclass
class Mesh:
    """One piece of collision mesh for Client.upload_meshes. World space, meters.

    positions: (N, 3) float32 vertices; indices: (M, 3) uint32 triangles into this mesh's
    vertices (counter-clockwise seen from the front; rays hit both sides). layer: 0..31, or None
    for the upload's layer rules applied to `name` (else 0)."""

    positions: np.ndarray
    indices: np.ndarray
    layer: Optional[int] = 0
    name: str = ""


@dataclasses.dataclass
class RaycastResult:
    """One row per ray, in the order of the request."""

    hit: np.ndarray  # (N,) bool
    distance_m: np.ndarray  # (N,) float32, from the origin along the normalized direction
    point: np.ndarray  # (N, 3) float32, world
    normal: np.ndarray  # (N, 3) float32, world, unit, facing the ray's origin
    layer: np.ndarray  # (N,) uint32
    triangle_index: np.ndarray  # (N,) uint32, in the level, in load order
    level_version: int = 0

    def __len__(self) -> int:
        return int(self.hit.shape[0])


def _rows(name: str, array: object, columns: int, rows: Optional[int] = None) -> np.ndarray:
    a = np.asarray(array, dtype=np.float32)
    if a.ndim == 1 and columns == 1:
        a = a.reshape(-1, 1)
    if a.ndim != 2 or a.shape[1] != columns:
        raise invalid(f"{name} has shape {np.shape(array)} (expected (N, {columns}))")
    if rows is not None and a.shape[0] != rows:
        raise invalid(f"{name} has {a.shape[0]} rows (expected {rows})")
    return np.ascontiguousarray(a)


@dataclasses.dataclass
class PackedPoses:
    """All characters of one frame in the packed form (PackedPoses of placement.proto): structure
    of arrays, about 40x cheaper to encode than nested messages. C characters, F feet in
    character order (feet_counts[i] feet of character i).

    roots (C, 10): root position xyz (m), root rotation xyzw, root velocity xyz (m/s).
    feet (F, 11): ankle position xyz (m), ankle rotation xyzw, toe position xyz (m), contact
    weight 0..1; NaN toe x or NaN weight = unset (no toe: the ankle algorithm; no weight:
    contact derived by the server). hip_positions (F, 3) and leg_lengths_m (F,): optional,
    NaN = unset. Build one with PackedPoses.make."""

    character_ids: np.ndarray  # (C,) uint64
    feet_counts: np.ndarray  # (C,) uint32
    roots: np.ndarray  # (C, 10) float32
    feet: np.ndarray  # (F, 11) float32
    hip_positions: Optional[np.ndarray] = None  # (F, 3) float32
    leg_lengths_m: Optional[np.ndarray] = None  # (F,) float32

    @staticmethod
    def make(
        character_ids: object,
        ankle_positions: object,
        ankle_rotations: Optional[object] = None,
        *,
        feet_per_character: int = 2,
        feet_counts: Optional[object] = None,
        toe_positions: Optional[object] = None,
        contact_weights: Optional[object] = None,
        root_positions: Optional[object] = None,
        root_rotations: Optional[object] = None,
        root_velocities: Optional[object] = None,
        hip_positions: Optional[object] = None,
        leg_lengths_m: Optional[object] = None,
    ) -> "PackedPoses":
        """From per-foot arrays (F, 3) / (F, 4) (or (C, K, 3) / (C, K, 4)) and per-character
        arrays (C, 3) / (C, 4). Defaults: identity rotations, zero velocity, roots under the
        mean ankle of each character at its lowest ankle height minus 0.08 m, no toes, derived
        contact, `feet_per_character` feet each (or `feet_counts`)."""
        ids = np.ascontiguousarray(character_ids, dtype=np.uint64).ravel()
        c = ids.size
        counts = (
            np.full(c, feet_per_character, dtype=np.uint32)
            if feet_counts is None
            else np.ascontiguousarray(feet_counts, dtype=np.uint32).ravel()
        )
        if counts.size != c:
            raise invalid(
                f"feet_counts has {counts.size} entries (expected {c}, one per character)"
            )
        f = int(counts.sum())
        flat3 = lambda name, a: _rows(name, np.asarray(a, np.float32).reshape(-1, 3), 3, f)
        ankles = flat3("ankle_positions", ankle_positions)
        feet = np.full((f, 11), np.nan, dtype=np.float32)
        feet[:, 0:3] = ankles
        if ankle_rotations is None:
            feet[:, 3:7] = (0.0, 0.0, 0.0, 1.0)
        else:
            feet[:, 3:7] = _rows(
                "ankle_rotations", np.asarray(ankle_rotations, np.float32).reshape(-1, 4), 4, f
            )
        if toe_positions is not None:
            feet[:, 7:10] = flat3("toe_positions", toe_positions)
        if contact_weights is not None:
            feet[:, 10] = _rows(
                "contact_weights", np.asarray(contact_weights, np.float32).reshape(-1, 1), 1, f
            )[:, 0]
        roots = np.zeros((c, 10), dtype=np.float32)
        roots[:, 6] = 1.0
        if root_positions is None:
            owner = np.repeat(np.arange(c), counts)
            if c:
                sums = np.zeros((c, 3), np.float64)
                np.add.at(sums, owner, ankles)
                mean = sums / np.maximum(counts, 1)[:, None]
                low = np.full(c, np.inf)
                np.minimum.at(low, owner, ankles[:, 1])
                roots[:, 0:3] = mean
                roots[:, 1] = np.where(np.isfinite(low), low - 0.08, 0.0)
        else:
            roots[:, 0:3] = _rows("root_positions", root_positions, 3, c)
        if root_rotations is not None:
            roots[:, 3:7] = _rows("root_rotations", root_rotations, 4, c)
        if root_velocities is not None:
            roots[:, 7:10] = _rows("root_velocities", root_velocities, 3, c)
        hips = None if hip_positions is None else flat3("hip_positions", hip_positions)
        legs = None
        if leg_lengths_m is not None:
            legs = _rows(
                "leg_lengths_m", np.asarray(leg_lengths_m, np.float32).reshape(-1, 1), 1, f
            )[:, 0]
        return PackedPoses(ids, counts, roots, feet, hips, legs)

    @property
    def character_count(self) -> int:
        return int(self.character_ids.size)

    @property
    def foot_count(self) -> int:
        return int(self.feet.shape[0])

    def validate(self) -> None:
        """Shapes only (the server checks the values, naming the field and index)."""
        c = self.character_ids.size
        if np.asarray(self.feet_counts).size != c:
            raise invalid(
                f"feet_counts has {np.asarray(self.feet_counts).size} entries (expected {c})"
            )
        _rows("roots", self.roots, 10, c)
        _rows("feet", self.feet, 11, int(np.asarray(self.feet_counts, np.uint64).sum()))
        if self.hip_positions is not None:
            _rows("hip_positions", self.hip_positions, 3, self.foot_count)
        if (
            self.leg_lengths_m is not None
            and np.asarray(self.leg_lengths_m).size != self.foot_count
        ):
            raise invalid(
                f"leg_lengths_m has {np.asarray(self.leg_lengths_m).size} entries "
                f"(expected {self.foot_count})"
            )

    def to_proto(self, out: placement_pb2.PackedPoses) -> None:
        """Writes these arrays into `out` (cleared first) through the wire format."""
        self.validate()
        out.Clear()
        data = (
            _wire.packed_varints(1, self.character_ids)
            + _wire.packed_varints(2, self.feet_counts)
            + _wire.packed_floats(3, self.roots)
            + _wire.packed_floats(4, self.feet)
        )
        if self.hip_positions is not None:
            data += _wire.packed_floats(5, self.hip_positions)
        if self.leg_lengths_m is not None:
            data += _wire.packed_floats(6, self.leg_lengths_m)
        out.MergeFromString(data)


@dataclasses.dataclass
class PackedCorrections:
    """The answer to a PackedPoses frame (CorrectionFrame with PackedCorrections), as arrays.
    Rows of `feet` and the per-foot arrays are in the request's foot order.

    feet (F, 15): ik position xyz (m), ik rotation xyzw, position weight, rotation weight
    (0..1; 0 = the animation as it is), ground point xyz (m), ground normal xyz (unit). Views of
    its columns: ik_position, ik_rotation, position_weight, rotation_weight, ground_point,
    ground_normal. foot_flags: bit 0 grounded, bit 1 locked, bit 2 plant predicted, bits 8..15
    ground layer. errors: character index -> why it was not solved (its rows stay, with zero
    weights and no flags, so the arrays keep the request's alignment). error / error_code: the
    whole frame was not solved (stream).
    """

    frame_id: int
    level_version: int
    server_time_us: int
    character_ids: np.ndarray  # (C,) uint64
    feet_counts: np.ndarray  # (C,) uint32, as requested
    pelvis_offsets: np.ndarray  # (C, 3) float32: add to the pelvis (hips), world, m
    feet: np.ndarray  # (F, 15) float32
    foot_flags: np.ndarray  # (F,) uint32
    contact_weight: np.ndarray  # (F,) float32: contact weight the solver used
    plant: np.ndarray  # (F, 4) float32: predicted plant point xyz (m), time to plant (s)
    ground_height_m: np.ndarray  # (C,) float32: ground under the capsule, world Y, m
    slope_deg: np.ndarray  # (C,) float32
    step_height_m: np.ndarray  # (C,) float32
    # (C,) uint32: bit 0 grounded, 1 step ahead, 2 climbable, 8..15 surface, 16..23 layer
    ground_flags: np.ndarray
    errors: dict[int, str]
    skipped_frames: int = 0
    error: str = ""
    error_code: int = 0

    @property
    def ik_position(self) -> np.ndarray:
        return self.feet[:, 0:3]

    @property
    def ik_rotation(self) -> np.ndarray:
        return self.feet[:, 3:7]

    @property
    def position_weight(self) -> np.ndarray:
        return self.feet[:, 7]

    @property
    def rotation_weight(self) -> np.ndarray:
        return self.feet[:, 8]

    @property
    def ground_point(self) -> np.ndarray:
        return self.feet[:, 9:12]

    @property
    def ground_normal(self) -> np.ndarray:
        return self.feet[:, 12:15]

    @property
    def grounded(self) -> np.ndarray:
        return (self.foot_flags & 1).astype(bool)

    @property
    def locked(self) -> np.ndarray:
        return (self.foot_flags & 2).astype(bool)

    @property
    def plant_predicted(self) -> np.ndarray:
        return (self.foot_flags & 4).astype(bool)

    @property
    def ground_layer(self) -> np.ndarray:
        return (self.foot_flags >> 8) & 0xFF

    def copy(self) -> "PackedCorrections":
        return dataclasses.replace(
            self,
            **{
                f.name: getattr(self, f.name).copy()
                for f in dataclasses.fields(self)
                if isinstance(getattr(self, f.name), (np.ndarray, dict))
            },
        )

    def scale_weights(self, scale: float) -> None:
        """Weights and pelvis offsets times `scale` (the fade of a Session while the server is
        away), in place."""
        if scale >= 1.0:
            return
        self.feet[:, 7:9] *= np.float32(scale)
        self.pelvis_offsets *= np.float32(scale)

    @staticmethod
    def from_proto(
        answer: placement_pb2.CorrectionFrame, feet_counts: np.ndarray
    ) -> "PackedCorrections":
        p = answer.packed
        fields = _wire.length_delimited_fields(p.SerializeToString())
        c = len(p.character_ids)
        feet = _wire.floats(fields, 3)
        f = feet.size // 15
        plant = _wire.floats(fields, 7)
        return PackedCorrections(
            frame_id=answer.frame_id,
            level_version=answer.level_version,
            server_time_us=answer.server_time_us,
            character_ids=np.fromiter(p.character_ids, dtype=np.uint64, count=c),
            feet_counts=np.asarray(feet_counts, dtype=np.uint32).copy(),
            pelvis_offsets=_wire.floats(fields, 2).reshape(-1, 3),
            feet=feet.reshape(f, 15),
            foot_flags=np.fromiter(p.foot_flags, dtype=np.uint32, count=len(p.foot_flags)),
            contact_weight=_wire.floats(fields, 6),
            plant=plant.reshape(-1, 4) if plant.size else np.zeros((0, 4), np.float32),
            ground_height_m=_wire.floats(fields, 8),
            slope_deg=_wire.floats(fields, 9),
            step_height_m=_wire.floats(fields, 10),
            ground_flags=np.fromiter(p.ground_flags, dtype=np.uint32, count=len(p.ground_flags)),
            errors={int(k): v for k, v in p.errors.items()},
            skipped_frames=answer.skipped_frames,
            error=answer.error,
            error_code=answer.error_code,
        )
