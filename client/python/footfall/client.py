"""footfall.Client: one connection (a gRPC channel) to a footfall server.

    import numpy as np, footfall
    client = footfall.Client("127.0.0.1:50051")
    client.upload_level("room", positions, indices, layer=0)   # (N, 3) float32, (M, 3) uint32
    hits = client.raycast("room", origins, directions, max_distance_m=10.0)
    hits.hit, hits.distance_m, hits.point, hits.normal, hits.layer   # one row per ray

Every call has a deadline (call_timeout_s, or level_timeout_s for loads and uploads, or the
call's own timeout_s) and raises FootfallError carrying the gRPC status code when it fails.
Thread-safety: every method may be called from any thread (gRPC channels are thread-safe).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Iterator, Optional, Sequence, Union

import grpc
import numpy as np

from . import _wire
from ._errors import FootfallError, from_rpc_error, invalid
from .types import LevelInfo, Mesh, PackedCorrections, PackedPoses, RaycastResult, SolverSettings
from .v1 import level_pb2, placement_pb2

if TYPE_CHECKING:
    from .session import Session

_LEVELS = "/footfall.v1.LevelService/"
_PLACEMENT = "/footfall.v1.FootPlacementService/"
_MIN_CHUNK_BYTES = 1 << 10
_MAX_CHUNK_BYTES = 64 << 20
# Worst case per triangle in a chunk: three indices and three fresh vertices (as the C++ client).
_BYTES_PER_TRIANGLE = 3 * 4 + 9 * 4

Pem = Union[str, bytes, None]


def _pem(value: Pem) -> Optional[bytes]:
    if value is None or value == "" or value == b"":
        return None
    return value.encode() if isinstance(value, str) else bytes(value)


class Client:
    """A connection to a footfall server at `address` ("host:port" or "unix:/path").

    Security, as the C++ ClientOptions: TLS when `tls` is true or any PEM is given (PEM text, not
    paths); `tls_root_certs_pem` verifies the server (None: gRPC's default roots);
    `tls_client_cert_pem` and `tls_client_key_pem` (both or neither) for mutual TLS;
    `tls_server_name` when the certificate names another host than the address;
    `auth_token` is sent as `authorization: Bearer TOKEN` on every call and stream.

    Raises FootfallError(UNAVAILABLE) when `require_connection` and the server is not reachable
    within `connect_timeout_s`; with require_connection=False it returns at once and the channel
    keeps trying in the background (what a tool wants when the server may start after it).
    """

    def __init__(
        self,
        address: str,
        *,
        connect_timeout_s: float = 2.0,
        require_connection: bool = True,
        call_timeout_s: float = 5.0,
        level_timeout_s: float = 60.0,
        upload_chunk_bytes: int = 1 << 20,
        max_message_bytes: int = 64 << 20,
        reconnect_min_s: float = 0.1,
        reconnect_max_s: float = 2.0,
        tls: bool = False,
        tls_root_certs_pem: Pem = None,
        tls_client_cert_pem: Pem = None,
        tls_client_key_pem: Pem = None,
        tls_server_name: str = "",
        auth_token: str = "",
    ) -> None:
        if not address:
            raise invalid("address is empty (expected host:port or unix:/path)")
        if connect_timeout_s < 0 or call_timeout_s <= 0 or level_timeout_s <= 0:
            raise invalid("timeouts must be positive (connect_timeout_s may be 0)")
        if not _MIN_CHUNK_BYTES <= upload_chunk_bytes <= _MAX_CHUNK_BYTES:
            raise invalid(
                f"upload_chunk_bytes is {upload_chunk_bytes} "
                f"(must be within [{_MIN_CHUNK_BYTES}, {_MAX_CHUNK_BYTES}])"
            )
        if reconnect_min_s <= 0 or reconnect_max_s < reconnect_min_s:
            raise invalid("reconnect_min_s must be positive and at most reconnect_max_s")
        for i, ch in enumerate(auth_token):
            if not 0x21 <= ord(ch) <= 0x7E:
                raise invalid(
                    f"auth_token character {i + 1} is 0x{ord(ch):02X} "
                    "(a token is visible ASCII, 0x21 to 0x7E)"
                )
        root, cert, key = (
            _pem(tls_root_certs_pem),
            _pem(tls_client_cert_pem),
            _pem(tls_client_key_pem),
        )
        if (cert is None) != (key is None):
            raise invalid(
                "tls_client_cert_pem and tls_client_key_pem go together (both or neither)"
            )
        use_tls = tls or root is not None or cert is not None
        self.address: str = address
        self.call_timeout_s = float(call_timeout_s)
        self.level_timeout_s = float(level_timeout_s)
        self.upload_chunk_bytes = int(upload_chunk_bytes)
        self._metadata: tuple[tuple[str, str], ...] = (
            (("authorization", "Bearer " + auth_token),) if auth_token else ()
        )
        options = [
            ("grpc.max_send_message_length", int(max_message_bytes)),
            ("grpc.max_receive_message_length", int(max_message_bytes)),
            ("grpc.initial_reconnect_backoff_ms", int(reconnect_min_s * 1000)),
            ("grpc.min_reconnect_backoff_ms", int(reconnect_min_s * 1000)),
            ("grpc.max_reconnect_backoff_ms", int(reconnect_max_s * 1000)),
        ]
        if use_tls:
            if tls_server_name:
                options.append(("grpc.ssl_target_name_override", tls_server_name))
            credentials = grpc.ssl_channel_credentials(root, key, cert)
            self._channel = grpc.secure_channel(address, credentials, options)
        else:
            self._channel = grpc.insecure_channel(address, options)
        identity = None  # requests already serialized: sent as they are
        self._raycast = self._channel.unary_unary(
            _LEVELS + "Raycast", identity, level_pb2.RaycastResponse.FromString
        )
        self._upload = self._channel.stream_unary(
            _LEVELS + "UploadLevel", identity, level_pb2.LevelInfo.FromString
        )
        self._load = self._channel.unary_unary(
            _LEVELS + "LoadLevel",
            level_pb2.LoadLevelRequest.SerializeToString,
            level_pb2.LevelInfo.FromString,
        )
        self._list = self._channel.unary_unary(
            _LEVELS + "ListLevels",
            level_pb2.ListLevelsRequest.SerializeToString,
            level_pb2.ListLevelsResponse.FromString,
        )
        self._unload = self._channel.unary_unary(
            _LEVELS + "UnloadLevel",
            level_pb2.UnloadLevelRequest.SerializeToString,
            level_pb2.UnloadLevelResponse.FromString,
        )
        self._correct = self._channel.unary_unary(
            _PLACEMENT + "Correct",
            placement_pb2.PoseFrame.SerializeToString,
            placement_pb2.CorrectionFrame.FromString,
        )
        self._stream = self._channel.stream_stream(
            _PLACEMENT + "StreamCorrections",
            placement_pb2.PoseFrame.SerializeToString,
            placement_pb2.CorrectionFrame.FromString,
        )
        if connect_timeout_s > 0:
            try:
                grpc.channel_ready_future(self._channel).result(timeout=connect_timeout_s)
            except grpc.FutureTimeoutError:
                if require_connection:
                    self._channel.close()
                    hint = (
                        " (over TLS: or the server's certificate is not signed by "
                        "tls_root_certs_pem, does not name the host, or the server refused this "
                        "client's certificate)"
                        if use_tls
                        else ""
                    )
                    raise FootfallError(
                        grpc.StatusCode.UNAVAILABLE,
                        f"no footfall server at {address} within "
                        f"{int(connect_timeout_s * 1000)} ms{hint}",
                    ) from None

    # ---- lifetime ---------------------------------------------------------------------------

    def close(self) -> None:
        """Closes the channel; calls in progress and open Sessions of this client end."""
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- levels -----------------------------------------------------------------------------

    def upload_level(
        self,
        level_id: str,
        positions: np.ndarray,
        indices: np.ndarray,
        layer: int = 0,
        *,
        name: str = "",
        timeout_s: Optional[float] = None,
    ) -> LevelInfo:
        """Uploads one triangle mesh as level `level_id` (an existing id is replaced atomically,
        version + 1). positions: (N, 3) float32 world vertices, meters; indices: (M, 3) uint32
        triangles; layer 0..31. Malformed input raises INVALID_ARGUMENT naming the argument and
        index before anything is sent."""
        return self.upload_meshes(
            level_id, [Mesh(positions, indices, layer, name)], timeout_s=timeout_s
        )

    def upload_meshes(
        self,
        level_id: str,
        meshes: Sequence[Mesh],
        *,
        layer_rules: Sequence[tuple[str, int]] = (),
        timeout_s: Optional[float] = None,
    ) -> LevelInfo:
        """Uploads several meshes (each with its own layer, or None for `layer_rules`: shell
        globs matched against Mesh.name, first match wins) as one level. Meshes are split into
        self-contained chunks of about upload_chunk_bytes. The level commits only when every
        triangle has arrived."""
        if not level_id:
            raise invalid("level_id is empty")
        checked = [_check_mesh(i, m) for i, m in enumerate(meshes)]
        header = level_pb2.UploadLevelChunk()
        header.header.level_id = level_id
        header.header.expected_triangle_count = sum(int(t.shape[0]) for _, t, _, _ in checked)
        for pattern, rule_layer in layer_rules:
            header.header.layer_rules.add(pattern=pattern, layer=int(rule_layer))
        per_chunk = max(1, self.upload_chunk_bytes // _BYTES_PER_TRIANGLE)

        def chunks() -> Iterator[bytes]:
            yield header.SerializeToString()
            for positions, triangles, mesh_layer, mesh_name in checked:
                for first in range(0, triangles.shape[0], per_chunk):
                    yield _mesh_chunk(
                        positions, triangles[first : first + per_chunk], mesh_layer, mesh_name
                    )

        try:
            info = self._upload(
                chunks(), timeout=timeout_s or self.level_timeout_s, metadata=self._metadata
            )
        except grpc.RpcError as e:
            raise from_rpc_error(e) from None
        return LevelInfo.from_proto(info)

    def load_level(
        self,
        level_id: str,
        path: str,
        *,
        layer_rules: Sequence[tuple[str, int]] = (),
        timeout_s: Optional[float] = None,
    ) -> LevelInfo:
        """Loads an OBJ, glTF or GLB file relative to the server's --asset-root."""
        request = level_pb2.LoadLevelRequest(level_id=level_id, path=path)
        for pattern, rule_layer in layer_rules:
            request.layer_rules.add(pattern=pattern, layer=int(rule_layer))
        return LevelInfo.from_proto(
            self._call(self._load, request, timeout_s or self.level_timeout_s)
        )

    def list_levels(self, *, timeout_s: Optional[float] = None) -> list[LevelInfo]:
        answer = self._call(self._list, level_pb2.ListLevelsRequest(), timeout_s)
        return [LevelInfo.from_proto(level) for level in answer.levels]

    def unload_level(self, level_id: str, *, timeout_s: Optional[float] = None) -> None:
        self._call(self._unload, level_pb2.UnloadLevelRequest(level_id=level_id), timeout_s)

    def raycast(
        self,
        level_id: str,
        origins: np.ndarray,
        directions: np.ndarray,
        max_distance_m: Union[float, np.ndarray] = 1000.0,
        *,
        layer_mask: Optional[int] = None,
        timeout_s: Optional[float] = None,
    ) -> RaycastResult:
        """Casts N rays: origins (N, 3) world, meters; directions (N, 3), any non-zero length
        (normalized by the server); max_distance_m a scalar or (N,), meters along the normalized
        direction (0 = 1000 m); layer_mask: bit i = layer i (None: all layers). Returns one row
        per ray: hit, distance_m, point, normal (unit, facing the origin), layer, ..."""
        o = _array3("origins", origins)
        d = _array3("directions", directions)
        n = o.shape[0]
        if d.shape[0] != n:
            raise invalid(f"directions has {d.shape[0]} rows (expected {n}, one per origin)")
        reach = np.broadcast_to(np.asarray(max_distance_m, dtype=np.float32), (n,))
        request = _wire.length_delimited(1, level_id.encode()) + _rays(o, d, reach, layer_mask)
        answer = self._call(self._raycast, request, timeout_s)
        return _raycast_result(answer, n)

    # ---- foot placement ---------------------------------------------------------------------

    def correct(
        self,
        poses: Union[PackedPoses, placement_pb2.PoseFrame],
        level_id: str = "",
        *,
        time_s: float = 0.0,
        settings: Optional[SolverSettings] = None,
        timeout_s: Optional[float] = None,
    ) -> Union[PackedCorrections, placement_pb2.CorrectionFrame]:
        """The one-shot, stateless Correct: PackedPoses -> PackedCorrections (numpy), or a
        PoseFrame message (nested form, footfall.v1.placement_pb2) -> CorrectionFrame message.
        A bad character comes back in its own error entry; a bad frame raises."""
        if isinstance(poses, PackedPoses):
            frame = placement_pb2.PoseFrame(level_id=level_id, frame_id=1, time_s=time_s)
            poses.to_proto(frame.packed)
        else:
            frame = placement_pb2.PoseFrame()
            frame.CopyFrom(poses)
            if level_id:
                frame.level_id = level_id
        if settings is not None:
            frame.settings.CopyFrom(settings.to_proto())
        answer = self._call(self._correct, frame, timeout_s)
        if isinstance(poses, PackedPoses):
            return PackedCorrections.from_proto(answer, poses.feet_counts)
        return answer

    def open_session(self, level_id: str = "", **options: object) -> "Session":
        """A StreamCorrections session (footfall.Session; options as its constructor)."""
        from .session import Session

        return Session(self, level_id, **options)  # type: ignore[arg-type]

    # ---- internals --------------------------------------------------------------------------

    def _call(
        self, method: grpc.UnaryUnaryMultiCallable, request: object, timeout_s: Optional[float]
    ):
        try:
            return method(
                request, timeout=timeout_s or self.call_timeout_s, metadata=self._metadata
            )
        except grpc.RpcError as e:
            raise from_rpc_error(e) from None


def _array3(name: str, value: object) -> np.ndarray:
    a = np.asarray(value, dtype=np.float32)
    if a.ndim == 1 and a.size == 3:
        a = a.reshape(1, 3)
    if a.ndim != 2 or a.shape[1] != 3:
        raise invalid(f"{name} has shape {np.shape(value)} (expected (N, 3))")
    return np.ascontiguousarray(a)


def _check_mesh(i: int, mesh: Mesh) -> tuple[np.ndarray, np.ndarray, Optional[int], str]:
    """Shapes, finiteness and index range, named like the C++ client's messages."""
    p = np.asarray(mesh.positions)
    if p.ndim != 2 or p.shape[1] != 3:
        raise invalid(f"meshes[{i}].positions has shape {p.shape} (expected (N, 3))")
    p = np.ascontiguousarray(p, dtype=np.float32)
    bad = np.argwhere(~np.isfinite(p))
    if bad.size:
        r, c = bad[0]
        raise invalid(f"meshes[{i}].positions[{r}][{c}] is {p[r, c]} (must be finite)")
    t = np.asarray(mesh.indices)
    if t.ndim != 2 or t.shape[1] != 3:
        raise invalid(f"meshes[{i}].indices has shape {t.shape} (expected (M, 3))")
    if t.size and not np.issubdtype(t.dtype, np.integer):
        raise invalid(f"meshes[{i}].indices has dtype {t.dtype} (expected integers, uint32)")
    t64 = t.astype(np.int64, copy=False)
    bad = np.argwhere((t64 < 0) | (t64 >= p.shape[0]))
    if bad.size:
        r, c = bad[0]
        raise invalid(
            f"meshes[{i}].indices[{r}][{c}] is {t64[r, c]} (beyond {p.shape[0]} vertices)"
        )
    if mesh.layer is not None and not 0 <= int(mesh.layer) <= 31:
        raise invalid(f"meshes[{i}].layer is {mesh.layer} (must be within [0, 31])")
    return p, t64.astype(np.uint32), None if mesh.layer is None else int(mesh.layer), mesh.name


def _mesh_chunk(
    positions: np.ndarray, triangles: np.ndarray, layer: Optional[int], name: str
) -> bytes:
    """UploadLevelChunk{mesh}: the triangles with only the vertices they use, reindexed (every
    chunk is self-contained)."""
    used, local = np.unique(triangles.ravel(), return_inverse=True)
    mesh = b""
    if layer is not None:
        mesh += bytes([0x08]) + _wire.varints(np.array([layer]))
    if name:
        mesh += _wire.length_delimited(2, name.encode())
    mesh += _wire.packed_floats(3, positions[used]) + _wire.packed_varints(4, local)
    return _wire.length_delimited(2, mesh)


def _rays(o: np.ndarray, d: np.ndarray, reach: np.ndarray, layer_mask: Optional[int]) -> bytes:
    """RaycastRequest.rays (field 2) for N rays, every ray the same size: Vec3 fields written
    even when zero, so each record has a fixed layout filled column by column."""
    n = o.shape[0]
    mask = (
        b""
        if layer_mask is None
        else bytes([0x20]) + _wire.varints(np.array([layer_mask & 0xFFFFFFFF]))
    )
    body = 39 + len(mask)  # origin 17, direction 17, max_distance_m 5, layer_mask
    if body >= 128:
        raise AssertionError("ray record length needs a one-byte varint")
    rec = np.zeros((n, 2 + body), dtype=np.uint8)
    rec[:, 0:2] = (0x12, body)
    for start, key, vec in ((2, 0x0A, o), (19, 0x12, d)):
        rec[:, start : start + 2] = (key, 15)
        for k, tag in enumerate((0x0D, 0x15, 0x1D)):
            at = start + 2 + 5 * k
            rec[:, at] = tag
            rec[:, at + 1 : at + 5] = vec[:, k].astype("<f4").view(np.uint8).reshape(n, 4)
    rec[:, 36] = 0x1D
    rec[:, 37:41] = reach.astype("<f4").view(np.uint8).reshape(n, 4)
    if mask:
        rec[:, 41:] = np.frombuffer(mask, dtype=np.uint8)
    return rec.tobytes()


def _raycast_result(answer: level_pb2.RaycastResponse, n: int) -> RaycastResult:
    hits = answer.hits
    if len(hits) != n:
        raise FootfallError(grpc.StatusCode.INTERNAL, f"{len(hits)} hits answered for {n} rays")
    hit = np.zeros(n, bool)
    distance = np.zeros(n, np.float32)
    point = np.zeros((n, 3), np.float32)
    normal = np.zeros((n, 3), np.float32)
    layer = np.zeros(n, np.uint32)
    triangle = np.zeros(n, np.uint32)
    for i, h in enumerate(hits):
        if not h.hit:
            continue
        hit[i] = True
        distance[i] = h.distance_m
        point[i] = (h.point.x, h.point.y, h.point.z)
        normal[i] = (h.normal.x, h.normal.y, h.normal.z)
        layer[i] = h.layer
        triangle[i] = h.triangle_index
    return RaycastResult(hit, distance, point, normal, layer, triangle, answer.level_version)
