"""footfall.Session: one StreamCorrections stream, used once per frame of a tool or a simulation.

    session = client.open_session("demo")
    session.submit(poses)                  # PackedPoses or a PoseFrame message; never blocks
    latest = session.latest()              # never blocks
    if latest.available:
        latest.corrections.ik_position, latest.corrections.position_weight, ...

The same behaviour as the C++ footfall::Session (client/include/footfall/session.h):
  * Latest wins. submit() puts the frame into a one-frame slot; gRPC's writer takes it once the
    previous write has gone out (one write in flight). A frame replaced in the slot before it was
    sent is counted as skipped locally; the server skips frames too when it falls behind
    (CorrectionFrame.skipped_frames). Memory is bounded: one frame waiting, one being written.
  * When the server is away (the stream is down, or no answer came for stale_after_s), latest()
    keeps returning the last answer with its weights and pelvis offsets scaled down linearly to
    0 over fade_time_s, then weight 0: the animation as it is. Meanwhile the session reconnects
    with exponential backoff (reconnect_min_s doubling up to reconnect_max_s, +-20% jitter, reset
    once a stream is answered) and resumes; sticky settings are sent again on the new stream until
    the server has applied them. A stream with frames written and no answer for stall_timeout_s
    is cancelled and reconnected (a hung server, a half-open connection).
  * correct() sends one frame on the stream and waits for its answer, never past its timeout.

Threads: one supervisor thread (reconnects, stall detection) and one reader thread per stream;
gRPC's own thread pulls frames from the slot. submit() converts on the caller's thread. Every
method may be called from any thread.
"""

from __future__ import annotations

import collections
import dataclasses
import random
import threading
import time
from typing import TYPE_CHECKING, Deque, Optional, Union

import grpc
import numpy as np

from ._errors import FootfallError, code_from_int, invalid
from .types import PackedCorrections, PackedPoses, SolverSettings
from .v1 import placement_pb2, types_pb2

if TYPE_CHECKING:
    from .client import Client

Answer = Union[PackedCorrections, placement_pb2.CorrectionFrame]
Poses = Union[PackedPoses, placement_pb2.PoseFrame]

# Written frames remembered for round trips and unpacking (as the C++ session).
_MAX_IN_FLIGHT = 65536


@dataclasses.dataclass
class Latest:
    """What Session.latest() returned."""

    available: bool  # an answer has arrived on this session; False: use the animation as it is
    frame_id: int  # the frame the answer belongs to
    age_s: float  # seconds since it arrived
    weight_scale: float  # 1 while the server answers; falls to 0 while it is away
    connected: bool  # the current stream has been answered (the server is there)
    # The answer with weights and pelvis offsets already scaled by weight_scale: PackedCorrections
    # for packed frames, a CorrectionFrame message for nested ones; None before the first answer.
    corrections: Optional[Answer]


@dataclasses.dataclass
class SessionStats:
    """Counters since the session was opened. Every submitted frame ends as exactly one of:
    answered, skipped locally, skipped by the server, lost (on a stream that ended), in flight."""

    frames_submitted: int = 0
    frames_sent: int = 0
    frames_answered: int = 0
    frames_skipped_local: int = 0
    frames_skipped_server: int = 0
    frames_lost: int = 0
    frame_errors: int = 0  # answers carrying a whole-frame error
    character_errors: int = 0  # characters answered with their own error
    streams_started: int = 0
    reconnects: int = 0  # a stream answered after an earlier one had ended
    connected: bool = False
    rtt_p50_ms: float = 0.0  # round trip submit -> answer, over the last rtt_window answers
    rtt_p99_ms: float = 0.0
    rtt_max_ms: float = 0.0
    rtt_samples: int = 0

    @property
    def frames_skipped(self) -> int:
        return self.frames_skipped_local + self.frames_skipped_server


@dataclasses.dataclass
class _InFlight:
    frame_id: int
    submitted: float  # time.monotonic() of submit
    packed: bool
    feet_counts: np.ndarray
    settings_version: int = 0
    settings: Optional[types_pb2.SolverSettings] = None


class _Stream:
    def __init__(self, generation: int) -> None:
        self.generation = generation
        self.call: Optional[grpc.Call] = None
        self.answered = False
        self.done = False
        self.cancel_requested = False
        self.settings_acked = 0
        self.reader: Optional[threading.Thread] = None


def fade_scale(since_fade_begin_s: float, fade_time_s: float) -> float:
    """1 before the fade begins, then linearly to 0 over fade_time_s (0: at once)."""
    if since_fade_begin_s <= 0.0:
        return 1.0
    if fade_time_s <= 0.0 or since_fade_begin_s >= fade_time_s:
        return 0.0
    return 1.0 - since_fade_begin_s / fade_time_s


class Session:
    """A StreamCorrections stream of `client` on level `level_id` (frames may name their own).

    settings: sticky SolverSettings sent with the first frame of every stream. Timing options in
    seconds: fade_time_s (0.3), stale_after_s (0.25), reconnect_min_s (0.1), reconnect_max_s
    (2.0), stall_timeout_s (3.0; 0 = never). rtt_window: answers the round-trip statistics are
    computed over [16, 65536]. Invalid options raise INVALID_ARGUMENT. The stream starts at once
    and never waits for the server."""

    def __init__(
        self,
        client: "Client",
        level_id: str = "",
        *,
        settings: Optional[SolverSettings] = None,
        fade_time_s: float = 0.3,
        stale_after_s: float = 0.25,
        reconnect_min_s: float = 0.1,
        reconnect_max_s: float = 2.0,
        stall_timeout_s: float = 3.0,
        rtt_window: int = 1024,
    ) -> None:
        if reconnect_min_s <= 0 or reconnect_max_s < reconnect_min_s:
            raise invalid("reconnect_min_s must be positive and at most reconnect_max_s")
        if fade_time_s < 0 or stale_after_s < 0 or stall_timeout_s < 0:
            raise invalid("fade_time_s, stale_after_s and stall_timeout_s may not be negative")
        if not 16 <= rtt_window <= 65536:
            raise invalid(f"rtt_window is {rtt_window} (must be within [16, 65536])")
        self.level_id = level_id
        self.fade_time_s = float(fade_time_s)
        self.stale_after_s = float(stale_after_s)
        self.reconnect_min_s = float(reconnect_min_s)
        self.reconnect_max_s = float(reconnect_max_s)
        self.stall_timeout_s = float(stall_timeout_s)
        self._client = client
        self._cv = threading.Condition()
        self._submit_lock = threading.Lock()
        self._correct_lock = threading.Lock()
        self._random = random.Random()
        self._closed = False
        self._generation = 0
        self._stream: Optional[_Stream] = None
        self._streams: list[_Stream] = []
        self._pending: Optional[placement_pb2.PoseFrame] = None
        self._pending_entry: Optional[_InFlight] = None
        self._in_flight: Deque[_InFlight] = collections.deque()
        self._last_frame_id = 0
        self._last_progress = time.monotonic()
        self._desired: Optional[types_pb2.SolverSettings] = None
        self._desired_version = 0
        self._accepted: Optional[types_pb2.SolverSettings] = None
        self._accepted_version = 0
        if settings is not None:
            self._desired = settings.to_proto()
            self._desired_version = 1
        self._latest: Optional[Answer] = None
        self._latest_arrival = 0.0
        self._disconnected_at = 0.0
        self._had_failure = False
        self._last_status = "none yet"
        self._attempts = 0
        self._next_attempt = 0.0
        self._awaited_id: Optional[int] = None
        self._awaited_result: Optional[Answer] = None
        self._awaited_superseded = False
        self._counters = SessionStats()
        self._rtt: Deque[float] = collections.deque(maxlen=int(rtt_window))
        with self._cv:  # the first stream now, so that correct() right after finds it
            self._start_stream_locked()
        self._supervisor = threading.Thread(
            target=self._supervise, name="footfall-session", daemon=True
        )
        self._supervisor.start()

    # ---- the engine side --------------------------------------------------------------------

    def submit(
        self,
        poses: Poses,
        *,
        frame_id: int = 0,
        time_s: Optional[float] = None,
        settings: Optional[SolverSettings] = None,
        level_id: str = "",
    ) -> int:
        """Hands the newest frame to the stream and returns its frame id (`frame_id`, the
        message's, or the previous id + 1 when 0). Never blocks for the server. `time_s`: the
        frame's clock, seconds (drives smoothing); `settings`: sticky from this frame on.
        PackedPoses go in the packed form, a PoseFrame message as it is (nested or packed)."""
        return self._submit(poses, frame_id, time_s, settings, level_id, awaited=False)

    def latest(self) -> Latest:
        """The newest answer, weights scaled by how long the server has been away. Never blocks."""
        with self._cv:
            answer = self._latest
            arrival = self._latest_arrival
            disconnected_at = self._disconnected_at
            connected = self._stream is not None and self._stream.answered
        if answer is None:
            return Latest(False, 0, 0.0, 0.0, connected, None)
        now = time.monotonic()
        fade_begin = arrival + self.stale_after_s
        if not connected:
            fade_begin = min(fade_begin, max(disconnected_at, arrival))
        scale = fade_scale(now - fade_begin, self.fade_time_s)
        out = _copy(answer)
        _scale(out, scale)
        return Latest(True, out.frame_id, now - arrival, scale, connected, out)

    def correct(
        self,
        poses: Poses,
        timeout_s: float = 1.0,
        *,
        frame_id: int = 0,
        time_s: Optional[float] = None,
        settings: Optional[SolverSettings] = None,
        level_id: str = "",
    ) -> Answer:
        """Sends `poses` on the stream and waits for its answer, at most timeout_s; not faded.
        Raises FootfallError: UNAVAILABLE (no stream up, or it ended meanwhile),
        DEADLINE_EXCEEDED, ABORTED (a newer frame from a concurrent submit was answered
        instead), CANCELLED (closing), or the frame's own error (e.g. NOT_FOUND for an unknown
        level). Per-character errors are in the answer, not raised."""
        deadline = time.monotonic() + timeout_s
        with self._correct_lock:
            with self._cv:
                if self._stream is None:
                    raise FootfallError(
                        grpc.StatusCode.UNAVAILABLE,
                        f"no stream to {self._client.address} "
                        f"(reconnecting after: {self._last_status})",
                    )
                generation = self._stream.generation
            fid = self._submit(poses, frame_id, time_s, settings, level_id, awaited=True)
            with self._cv:

                def changed() -> bool:
                    return self._stream is None or self._stream.generation != generation

                self._cv.wait_for(
                    lambda: self._awaited_result is not None
                    or self._awaited_superseded
                    or self._closed
                    or changed(),
                    timeout=max(0.0, deadline - time.monotonic()),
                )
                result = self._awaited_result
                if result is not None:
                    error = None
                elif self._awaited_superseded:
                    error = FootfallError(
                        grpc.StatusCode.ABORTED, f"frame {fid} was superseded by a newer frame"
                    )
                elif self._closed:
                    error = FootfallError(grpc.StatusCode.CANCELLED, "the session is closing")
                elif changed():
                    error = FootfallError(
                        grpc.StatusCode.UNAVAILABLE,
                        f"the stream ended before frame {fid} was answered: {self._last_status}",
                    )
                else:
                    error = FootfallError(
                        grpc.StatusCode.DEADLINE_EXCEEDED,
                        f"frame {fid} not answered within {int(timeout_s * 1000)} ms",
                    )
                self._awaited_id = None
                self._awaited_result = None
                self._awaited_superseded = False
        if error is not None:
            raise error
        assert result is not None
        if result.error:
            raise FootfallError(code_from_int(result.error_code), result.error)
        return _copy(result)

    def stats(self) -> SessionStats:
        with self._cv:
            stats = dataclasses.replace(self._counters)
            stats.connected = self._stream is not None and self._stream.answered
            samples = sorted(self._rtt)
        stats.rtt_samples = len(samples)
        if samples:
            rank = lambda p: samples[
                min(len(samples), max(1, int(np.ceil(p / 100.0 * len(samples))))) - 1
            ]
            stats.rtt_p50_ms, stats.rtt_p99_ms, stats.rtt_max_ms = rank(50), rank(99), samples[-1]
        return stats

    def close(self) -> None:
        """Cancels the stream (the server frees its state at once) and joins the threads."""
        with self._cv:
            if self._closed:
                return
            self._closed = True
            self._cv.notify_all()
        self._supervisor.join()
        with self._cv:
            streams = list(self._streams)
        for s in streams:
            if s.call is not None:
                s.call.cancel()
        for s in streams:
            if s.reader is not None:
                s.reader.join(timeout=5.0)

    def __enter__(self) -> "Session":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- internals --------------------------------------------------------------------------

    def _submit(
        self,
        poses: Poses,
        frame_id: int,
        time_s: Optional[float],
        settings: Optional[SolverSettings],
        level_id: str,
        awaited: bool,
    ) -> int:
        with self._submit_lock:
            if isinstance(poses, PackedPoses):
                frame = placement_pb2.PoseFrame()
                poses.to_proto(frame.packed)
                packed = True
            elif isinstance(poses, placement_pb2.PoseFrame):
                frame = placement_pb2.PoseFrame()
                frame.CopyFrom(poses)
                packed = frame.HasField("packed")
            else:
                raise invalid(
                    f"poses is a {type(poses).__name__} "
                    "(expected PackedPoses or footfall.v1.PoseFrame)"
                )
            fid = frame_id or frame.frame_id or self._last_frame_id + 1
            self._last_frame_id = max(self._last_frame_id, fid)
            frame.frame_id = fid
            if time_s is not None:
                frame.time_s = time_s
            if level_id:
                frame.level_id = level_id
            elif not frame.level_id:
                frame.level_id = self.level_id
            if settings is not None:
                frame.settings.CopyFrom(settings.to_proto())
            counts = (
                np.array(frame.packed.feet_counts, dtype=np.uint32)
                if packed
                else np.zeros(0, np.uint32)
            )
            entry = _InFlight(fid, time.monotonic(), packed, counts)
            with self._cv:
                self._counters.frames_submitted += 1
                if self._pending is not None:
                    # Latest wins: the unsent frame is dropped (its settings live on in _desired).
                    self._counters.frames_skipped_local += 1
                    if self._awaited_id is not None and self._awaited_id == self._pending.frame_id:
                        self._awaited_superseded = True
                if frame.HasField("settings"):
                    merged = types_pb2.SolverSettings()
                    if self._desired is not None:
                        merged.CopyFrom(self._desired)
                    merged.MergeFrom(frame.settings)
                    self._desired = merged
                    self._desired_version += 1
                self._pending = frame
                self._pending_entry = entry
                if awaited:
                    self._awaited_id = fid
                    self._awaited_result = None
                    self._awaited_superseded = False
                self._cv.notify_all()
            return fid

    def _requests(self, stream: _Stream):
        """The request iterator of one stream. gRPC asks for the next frame only once the
        previous one is written, so this is the one-write-in-flight, latest-wins slot."""
        while True:
            with self._cv:
                self._cv.wait_for(
                    lambda: self._closed
                    or stream.done
                    or (self._pending is not None and self._stream is stream)
                )
                if self._closed or stream.done:
                    return
                frame, entry = self._pending, self._pending_entry
                self._pending = self._pending_entry = None
                assert frame is not None and entry is not None
                if self._desired is not None and self._desired_version > stream.settings_acked:
                    # Not yet applied on this stream: the whole merged set (with the frame's).
                    frame.settings.CopyFrom(self._desired)
                    entry.settings_version = self._desired_version
                    entry.settings = self._desired
                else:
                    frame.ClearField("settings")
                if not self._in_flight:
                    self._last_progress = time.monotonic()
                if len(self._in_flight) >= _MAX_IN_FLIGHT:
                    self._in_flight.popleft()
                self._in_flight.append(entry)
                self._counters.frames_sent += 1
            yield frame

    def _supervise(self) -> None:
        with self._cv:
            while not self._closed:
                now = time.monotonic()
                if self._stream is None:
                    if now >= self._next_attempt:
                        self._start_stream_locked()
                        continue
                    self._cv.wait(timeout=self._next_attempt - now)
                    continue
                s = self._stream
                stall = self.stall_timeout_s
                if (
                    stall > 0
                    and self._in_flight
                    and not s.cancel_requested
                    and now - self._last_progress > stall
                ):
                    s.cancel_requested = True
                    if s.call is not None:
                        s.call.cancel()  # the reader sees CANCELLED; _on_done schedules the retry
                    continue
                self._cv.wait(timeout=max(stall / 4, 0.01) if stall > 0 else 1.0)

    def _start_stream_locked(self) -> None:
        self._generation += 1
        s = _Stream(self._generation)
        try:
            s.call = self._client._stream(self._requests(s), metadata=self._client._metadata)
        except ValueError as e:  # the Client was closed: no stream now, try again later
            self._last_status = str(e)
            self._next_attempt = time.monotonic() + self._backoff_locked()
            return
        self._stream = s
        self._streams = [x for x in self._streams if not x.done] + [s]
        self._counters.streams_started += 1
        s.reader = threading.Thread(
            target=self._read, args=(s,), name="footfall-stream", daemon=True
        )
        s.reader.start()

    def _read(self, s: _Stream) -> None:
        status = "the server ended the stream"
        try:
            assert s.call is not None
            for answer in s.call:
                self._on_answer(s, answer)
        except grpc.RpcError as e:
            status = f"{e.code().name}: {e.details()}" if hasattr(e, "code") else str(e)
        self._on_done(s, status)

    def _on_answer(self, s: _Stream, answer: placement_pb2.CorrectionFrame) -> None:
        now = time.monotonic()
        fid = answer.frame_id
        sent: Optional[_InFlight] = None
        with self._cv:
            while self._in_flight and self._in_flight[0].frame_id < fid:
                self._in_flight.popleft()  # skipped by the server (counted in skipped_frames)
            if self._in_flight and self._in_flight[0].frame_id == fid:
                sent = self._in_flight.popleft()
        packed = sent.packed if sent is not None else answer.HasField("packed")
        decoded: Answer
        if packed:
            counts = sent.feet_counts if sent is not None else np.zeros(0, np.uint32)
            decoded = PackedCorrections.from_proto(answer, counts)
            character_errors = len(decoded.errors)
        else:
            decoded = answer
            character_errors = sum(1 for c in answer.characters if c.error)
        with self._cv:
            c = self._counters
            c.frames_answered += 1
            c.frames_skipped_server += answer.skipped_frames
            c.character_errors += character_errors
            if answer.error:
                c.frame_errors += 1
            if sent is not None:
                self._rtt.append((now - sent.submitted) * 1000.0)
                if sent.settings_version > 0:
                    self._acknowledge_settings_locked(s, sent, answer)
            self._last_progress = now
            if not s.answered:
                s.answered = True
                self._attempts = 0
                if self._had_failure:
                    c.reconnects += 1
                    self._had_failure = False
            if self._awaited_id is not None and self._awaited_result is None:
                if fid == self._awaited_id:
                    self._awaited_result = decoded
                elif fid > self._awaited_id:
                    self._awaited_superseded = True
            self._latest = decoded
            self._latest_arrival = now
            self._cv.notify_all()

    def _acknowledge_settings_locked(
        self, s: _Stream, sent: _InFlight, answer: placement_pb2.CorrectionFrame
    ) -> None:
        if not answer.error:
            s.settings_acked = max(s.settings_acked, sent.settings_version)
            if sent.settings_version > self._accepted_version:
                self._accepted_version = sent.settings_version
                self._accepted = sent.settings
        elif (
            answer.error_code == grpc.StatusCode.INVALID_ARGUMENT.value[0]
            and sent.settings_version > self._accepted_version
        ):
            # The server refused the settings: back to the last accepted set, as a new version
            # so that it is sent until applied.
            self._desired = (
                self._accepted if self._accepted is not None else types_pb2.SolverSettings()
            )
            self._desired_version += 1

    def _on_done(self, s: _Stream, status: str) -> None:
        with self._cv:
            s.done = True
            if self._stream is s:
                now = time.monotonic()
                self._stream = None
                self._counters.frames_lost += len(self._in_flight)
                self._in_flight.clear()
                # The fade starts at the first loss after the last answer (failed reconnects
                # must not move it later).
                if self._disconnected_at <= self._latest_arrival:
                    self._disconnected_at = now
                self._had_failure = True
                self._last_status = status
                self._next_attempt = now + self._backoff_locked()
            self._cv.notify_all()

    def _backoff_locked(self) -> float:
        base = min(self.reconnect_min_s * (2.0 ** min(self._attempts, 30)), self.reconnect_max_s)
        self._attempts += 1
        return min(base * self._random.uniform(0.8, 1.2), self.reconnect_max_s)


def _copy(answer: Answer) -> Answer:
    if isinstance(answer, PackedCorrections):
        return answer.copy()
    out = placement_pb2.CorrectionFrame()
    out.CopyFrom(answer)
    return out


def _scale(answer: Answer, scale: float) -> None:
    if scale >= 1.0:
        return
    if isinstance(answer, PackedCorrections):
        answer.scale_weights(scale)
        return
    for c in answer.characters:
        c.pelvis_offset.x *= scale
        c.pelvis_offset.y *= scale
        c.pelvis_offset.z *= scale
        for f in c.feet:
            f.position_weight *= scale
            f.rotation_weight *= scale
