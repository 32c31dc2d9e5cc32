"""Errors are FootfallError exceptions carrying the gRPC status code, with a message that names
what was wrong; a bad character in a frame gets its own error and the rest is answered."""

from __future__ import annotations

import socket

import grpc
import numpy as np
import pytest

import footfall
from geometry import quad
from test_stream import FLOOR_Y, crowd


def code_of(call) -> grpc.StatusCode:
    with pytest.raises(footfall.FootfallError) as e:
        call()
    # Both idioms: footfall's attribute and grpc.RpcError's methods.
    assert isinstance(e.value, grpc.RpcError)
    assert isinstance(e.value.code(), grpc.StatusCode)
    assert e.value.code == e.value.code() and e.value.status_code is e.value.code()
    assert e.value.details() == e.value.details and isinstance(e.value.details, str)
    assert str(e.value).startswith(e.value.code.name + ": ")
    return e.value.code()


def test_unknown_level_is_not_found_everywhere(server):
    client = footfall.Client(server.address)
    assert (
        code_of(lambda: client.raycast("missing", [[0, 1, 0]], [[0, -1, 0]]))
        == grpc.StatusCode.NOT_FOUND
    )
    assert code_of(lambda: client.correct(crowd(3), "missing")) == grpc.StatusCode.NOT_FOUND
    with client.open_session("missing") as session:
        # The stream stays up; the frame's error comes back as the frame's status code.
        assert (
            code_of(lambda: session.correct(crowd(3), timeout_s=5.0)) == grpc.StatusCode.NOT_FOUND
        )
        assert session.stats().frame_errors == 1


def test_bad_meshes_are_refused_before_sending_naming_the_argument(server):
    client = footfall.Client(server.address)
    p, t = quad(0, 1, 0, 1)
    bad_index = t.copy()
    bad_index[1, 2] = 40
    with pytest.raises(footfall.FootfallError) as e:
        client.upload_level("bad", p, bad_index)
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert "indices[1][2] is 40" in e.value.details
    nan = p.copy()
    nan[2, 1] = np.nan
    with pytest.raises(footfall.FootfallError) as e:
        client.upload_level("bad", nan, t)
    assert "positions[2][1]" in e.value.details
    assert (
        code_of(lambda: client.upload_level("bad", p[:, :2], t)) == grpc.StatusCode.INVALID_ARGUMENT
    )
    assert (
        code_of(lambda: client.upload_level("bad", p, t, layer=32))
        == grpc.StatusCode.INVALID_ARGUMENT
    )
    assert code_of(lambda: client.upload_level("", p, t)) == grpc.StatusCode.INVALID_ARGUMENT
    assert (
        code_of(lambda: client.raycast("demo", [[0, 1, 0]], [[0, -1, 0], [0, -1, 0]]))
        == grpc.StatusCode.INVALID_ARGUMENT
    )
    assert "bad" not in [level.level_id for level in client.list_levels()]


def test_the_server_names_a_bad_setting_and_a_bad_character(server):
    client = footfall.Client(server.address)
    client.upload_level("floor", *quad(-30, 30, -30, 30, y=FLOOR_Y))
    with pytest.raises(footfall.FootfallError) as e:
        client.correct(crowd(2), "floor", settings=footfall.SolverSettings(probe_count=4))
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert "probe_count" in e.value.details
    poses = crowd(3)
    poses.feet[3, 1] = np.nan  # character 1, its second foot
    with client.open_session("floor") as session:
        answer = session.correct(poses, timeout_s=5.0)
    assert list(answer.errors) == [1]
    assert "feet" in answer.errors[1]
    assert answer.grounded[[0, 1, 4, 5]].all()
    assert (answer.position_weight[[2, 3]] == 0).all()


def test_no_server_is_unavailable():
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"127.0.0.1:{port}"
    assert (
        code_of(lambda: footfall.Client(address, connect_timeout_s=0.2))
        == grpc.StatusCode.UNAVAILABLE
    )
    client = footfall.Client(address, require_connection=False)
    assert code_of(lambda: client.raycast("demo", [[0, 1, 0]], [[0, -1, 0]], timeout_s=0.5)) in (
        grpc.StatusCode.UNAVAILABLE,
        grpc.StatusCode.DEADLINE_EXCEEDED,
    )
    with client.open_session("demo", reconnect_min_s=0.05) as session:
        session.submit(crowd(2))  # never blocks, never raises
        latest = session.latest()
        assert not latest.available and not latest.connected and latest.corrections is None
        assert code_of(lambda: session.correct(crowd(2), timeout_s=0.2)) in (
            grpc.StatusCode.UNAVAILABLE,
            grpc.StatusCode.DEADLINE_EXCEEDED,
        )


def test_bad_options_are_invalid_arguments():
    assert code_of(lambda: footfall.Client("")) == grpc.StatusCode.INVALID_ARGUMENT
    assert (
        code_of(lambda: footfall.Client("127.0.0.1:1", auth_token="a b"))
        == grpc.StatusCode.INVALID_ARGUMENT
    )
    assert (
        code_of(lambda: footfall.Client("127.0.0.1:1", tls_client_cert_pem="x"))
        == grpc.StatusCode.INVALID_ARGUMENT
    )
