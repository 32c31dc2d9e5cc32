"""footfall: the Python client of the footfall foot placement service.

    import footfall
    client = footfall.Client("127.0.0.1:50051")
    client.upload_level("room", positions, indices)            # (N, 3) float32, (M, 3) uint32
    hits = client.raycast("room", origins, directions, max_distance_m=10.0)
    with client.open_session("room") as session:
        session.submit(footfall.PackedPoses.make(ids, ankles))  # never blocks
        latest = session.latest()                                # faded while the server is away

Canonical frame everywhere: right-handed, +Y up, meters, seconds; quaternions x, y, z, w.
Errors are footfall.FootfallError, carrying the gRPC status code (`.code`).
The generated protobuf and gRPC modules are footfall.v1.{types,level,placement}_pb2(_grpc).
"""

from ._errors import FootfallError
from .client import Client
from .session import Latest, Session, SessionStats
from .types import (
    Algorithm,
    LevelInfo,
    Mesh,
    PackedCorrections,
    PackedPoses,
    RaycastResult,
    SolverSettings,
)

__version__ = "0.1.0"
__all__ = [
    "Algorithm",
    "Client",
    "FootfallError",
    "Latest",
    "LevelInfo",
    "Mesh",
    "PackedCorrections",
    "PackedPoses",
    "RaycastResult",
    "Session",
    "SessionStats",
    "SolverSettings",
]
