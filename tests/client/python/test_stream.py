"""Session (StreamCorrections) and Correct with the packed form: 1,000 characters a frame."""

from __future__ import annotations

import time

import numpy as np

import footfall
from footfall.v1 import placement_pb2, types_pb2
from geometry import quad

FLOOR_Y = 0.4  # the uploaded floor's height, m
FOOT_HEIGHT_M = 0.08  # the solver's default ankle height above the sole


def crowd(n: int, lift_m: float = 0.05, seed: int = 1) -> footfall.PackedPoses:
    """n characters standing on FLOOR_Y, two feet each, ankles lift_m above their planted height
    (the solver must pull them down onto the floor)."""
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-20, 20, size=(n, 3)).astype(np.float32)
    centers[:, 1] = FLOOR_Y
    ankles = np.repeat(centers, 2, axis=0)
    ankles[0::2, 0] -= 0.12
    ankles[1::2, 0] += 0.12
    ankles[:, 1] = FLOOR_Y + FOOT_HEIGHT_M + lift_m
    return footfall.PackedPoses.make(
        np.arange(1000, 1000 + n), ankles, contact_weights=np.ones(2 * n), root_positions=centers
    )


def wait_for(predicate, timeout_s: float = 10.0, step_s: float = 0.01) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(step_s)
    return predicate()


def expect_on_floor(answer: footfall.PackedCorrections, poses: footfall.PackedPoses) -> None:
    assert answer.character_ids.tolist() == poses.character_ids.tolist()
    assert answer.feet.shape == (poses.foot_count, 15)
    assert not answer.errors
    assert answer.grounded.all()
    np.testing.assert_allclose(answer.ik_position[:, 1], FLOOR_Y + FOOT_HEIGHT_M, atol=2e-3)
    np.testing.assert_allclose(answer.ik_position[:, [0, 2]], poses.feet[:, [0, 2]], atol=2e-3)
    np.testing.assert_allclose(answer.ground_point[:, 1], FLOOR_Y, atol=1e-4)
    np.testing.assert_allclose(
        answer.ground_normal, np.tile([0, 1, 0], (poses.foot_count, 1)), atol=1e-4
    )
    assert (answer.position_weight > 0.99).all()
    norms = np.linalg.norm(answer.ik_rotation, axis=1)
    np.testing.assert_allclose(norms, 1.0, atol=1e-4)


def test_correct_answers_1000_packed_characters_on_the_floor(server):
    client = footfall.Client(server.address)
    client.upload_level("floor", *quad(-30, 30, -30, 30, y=FLOOR_Y))
    poses = crowd(1000)
    answer = client.correct(poses, "floor")
    assert isinstance(answer, footfall.PackedCorrections)
    expect_on_floor(answer, poses)


def test_a_stream_of_1000_characters_in_the_packed_form(server):
    client = footfall.Client(server.address)
    client.upload_level("floor", *quad(-30, 30, -30, 30, y=FLOOR_Y))
    poses = crowd(1000)
    with client.open_session("floor") as session:
        assert not session.latest().available
        frames = 60
        for i in range(frames):
            session.submit(poses, time_s=i / 60.0)  # never blocks: latest wins
        assert wait_for(lambda: session.latest().frame_id == frames)
        latest = session.latest()
        assert latest.available and latest.connected and latest.weight_scale == 1.0
        expect_on_floor(latest.corrections, poses)
        # The synchronous path on the same stream.
        answer = session.correct(poses, timeout_s=5.0, time_s=2.0)
        assert answer.frame_id == frames + 1
        expect_on_floor(answer, poses)
        stats = session.stats()
    assert stats.frames_submitted == frames + 1
    # Every frame is accounted for: answered, or skipped (latest wins) locally or by the server.
    assert stats.frames_answered + stats.frames_skipped == frames + 1
    assert stats.frames_lost == 0 and stats.character_errors == 0 and stats.frame_errors == 0
    assert stats.rtt_samples == stats.frames_answered and stats.rtt_p99_ms > 0


def test_sticky_settings_reach_the_server(server):
    client = footfall.Client(server.address)
    client.upload_level("floor", *quad(-30, 30, -30, 30, y=FLOOR_Y))
    poses = crowd(8)
    high = footfall.SolverSettings(foot_height_m=0.12, smoothing_hz=0.0)
    with client.open_session("floor", settings=high) as session:
        answer = session.correct(poses, timeout_s=5.0)
        np.testing.assert_allclose(answer.ik_position[:, 1], FLOOR_Y + 0.12, atol=2e-3)
        # A frame's settings stick for the frames after it.
        session.correct(poses, timeout_s=5.0, settings=footfall.SolverSettings(foot_height_m=0.1))
        answer = session.correct(poses, timeout_s=5.0)
        np.testing.assert_allclose(answer.ik_position[:, 1], FLOOR_Y + 0.1, atol=2e-3)
    one_shot = client.correct(poses, "floor", settings=footfall.SolverSettings(foot_height_m=0.05))
    np.testing.assert_allclose(one_shot.ik_position[:, 1], FLOOR_Y + 0.05, atol=2e-3)


def test_every_proto_setting_is_a_solver_settings_field():
    proto_fields = {f.name for f in types_pb2.SolverSettings.DESCRIPTOR.fields}
    python_fields = set(footfall.SolverSettings.__dataclass_fields__)
    assert python_fields == proto_fields
    everything = footfall.SolverSettings(**{name: 1 for name in proto_fields})
    assert {f.name for f, _ in everything.to_proto().ListFields()} == proto_fields


def test_nested_frames_as_messages(server):
    client = footfall.Client(server.address)
    client.upload_level("floor", *quad(-30, 30, -30, 30, y=FLOOR_Y))
    frame = placement_pb2.PoseFrame(time_s=0.0)
    c = frame.characters.add(character_id=5)
    c.root_position.y = FLOOR_Y
    c.root_rotation.w = 1
    foot = c.feet.add(contact_weight=1.0)
    foot.ankle_position.y = FLOOR_Y + 0.3
    foot.ankle_rotation.w = 1
    answer = client.correct(frame, "floor")
    assert isinstance(answer, placement_pb2.CorrectionFrame)
    assert (
        answer.characters[0].feet[0].ik_position.y == np.float32(FLOOR_Y + FOOT_HEIGHT_M)
        or abs(answer.characters[0].feet[0].ik_position.y - (FLOOR_Y + FOOT_HEIGHT_M)) < 2e-3
    )
    with client.open_session("floor") as session:
        streamed = session.correct(frame, timeout_s=5.0)
        assert abs(streamed.characters[0].feet[0].ik_position.y - (FLOOR_Y + FOOT_HEIGHT_M)) < 2e-3


def test_when_the_server_goes_away_latest_fades_to_zero_and_the_session_reconnects(server):
    client = footfall.Client(server.address)
    client.upload_level("floor", *quad(-30, 30, -30, 30, y=FLOOR_Y))
    poses = crowd(4)
    with client.open_session(
        "floor", fade_time_s=0.3, stale_after_s=0.25, reconnect_min_s=0.05, reconnect_max_s=0.2
    ) as session:
        session.correct(poses, timeout_s=5.0)
        server.kill()
        # Weights and pelvis fade to 0: the animation as it is, while the server is away.
        assert wait_for(lambda: session.latest().weight_scale == 0.0, timeout_s=5.0)
        faded = session.latest()
        assert faded.available and not faded.connected
        assert (faded.corrections.position_weight == 0).all()
        assert (faded.corrections.rotation_weight == 0).all()
        assert server.restart()
        restarted = footfall.Client(server.address)
        restarted.upload_level("floor", *quad(-30, 30, -30, 30, y=FLOOR_Y))

        def answered_again() -> bool:
            session.submit(poses)
            latest = session.latest()
            return latest.connected and latest.weight_scale == 1.0

        assert wait_for(answered_again, timeout_s=10.0, step_s=0.02)
        assert session.stats().reconnects >= 1
        expect_on_floor(session.latest().corrections, poses)
