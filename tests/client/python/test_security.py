"""TLS (server certificate verified against a CA, mutual TLS) and bearer tokens, like the C++
client's ClientOptions. Certificates are made at test time with the openssl CLI."""

from __future__ import annotations

import pathlib
import subprocess

import grpc
import numpy as np
import pytest

import footfall
from geometry import quad
from test_stream import crowd

TOKEN = "python-test-token-7f3a"


def make_certificates(d: pathlib.Path) -> pathlib.Path:
    key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes"
    (d / "server.ext").write_text(
        "subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=critical,CA:FALSE\n"
        "keyUsage=critical,digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth\n"
    )
    (d / "client.ext").write_text(
        "basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyEncipherment\n"
        "extendedKeyUsage=clientAuth\n"
    )
    ca_ext = (
        "-addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign"
    )
    for command in [
        f"openssl req -x509 {key} -days 2 -subj '/CN=footfall test CA' -keyout {d}/ca.key "
        f"-out {d}/ca.pem {ca_ext}",
        f"openssl req {key} -subj '/CN=localhost' -keyout {d}/server.key -out {d}/server.csr",
        f"openssl x509 -req -days 2 -in {d}/server.csr -CA {d}/ca.pem -CAkey {d}/ca.key "
        "-set_serial 2 "
        f"-extfile {d}/server.ext -out {d}/server.pem",
        f"openssl req {key} -subj '/CN=footfall test client' -keyout {d}/client.key "
        f"-out {d}/client.csr",
        f"openssl x509 -req -days 2 -in {d}/client.csr -CA {d}/ca.pem -CAkey {d}/ca.key "
        "-set_serial 3 "
        f"-extfile {d}/client.ext -out {d}/client.pem",
    ]:
        done = subprocess.run(command, shell=True, capture_output=True, text=True)
        assert (
            done.returncode == 0
        ), f"{command}: {done.stderr} (scripts/install-deps.sh installs openssl)"
    return d


def test_tokens_are_sent_on_every_call_and_stream(make_server, tmp_path):
    tokens = tmp_path / "tokens"
    tokens.write_text(TOKEN + "\n")
    server = make_server("--auth-token-file", str(tokens))
    anonymous = footfall.Client(server.address)
    with pytest.raises(footfall.FootfallError) as e:
        anonymous.list_levels()
    assert e.value.code == grpc.StatusCode.UNAUTHENTICATED
    with pytest.raises(footfall.FootfallError) as e:
        footfall.Client(server.address, auth_token="wrong").raycast(
            "demo", [[0, 1, 0]], [[0, -1, 0]]
        )
    assert e.value.code == grpc.StatusCode.UNAUTHENTICATED

    client = footfall.Client(server.address, auth_token=TOKEN)
    client.upload_level("floor", *quad(-30, 30, -30, 30, y=0.4))
    assert client.raycast("floor", [[0, 1, 0]], [[0, -1, 0]]).hit[0]
    with client.open_session("floor") as session:
        answer = session.correct(crowd(5), timeout_s=5.0)
        assert answer.grounded.all()


def test_mutual_tls_with_a_token(make_server, tmp_path):
    d = make_certificates(tmp_path)
    (tmp_path / "tokens").write_text(TOKEN + "\n")
    server = make_server(
        "--tls-cert",
        str(d / "server.pem"),
        "--tls-key",
        str(d / "server.key"),
        "--tls-client-ca",
        str(d / "ca.pem"),
        "--auth-token-file",
        str(tmp_path / "tokens"),
    )
    ca = (d / "ca.pem").read_bytes()
    client = footfall.Client(
        server.address,
        tls_root_certs_pem=ca,
        tls_client_cert_pem=(d / "client.pem").read_bytes(),
        tls_client_key_pem=(d / "client.key").read_bytes(),
        auth_token=TOKEN,
    )
    client.upload_level("floor", *quad(-30, 30, -30, 30, y=0.4))
    hits = client.raycast("floor", [[1, 2, 1]], [[0, -1, 0]])
    np.testing.assert_allclose(hits.distance_m, [1.6], atol=1e-5)
    with client.open_session("floor") as session:
        assert session.correct(crowd(3), timeout_s=5.0).grounded.all()
    # Without a client certificate the handshake fails: the server is not reachable.
    with pytest.raises(footfall.FootfallError) as e:
        footfall.Client(
            server.address, tls_root_certs_pem=ca, auth_token=TOKEN, connect_timeout_s=1.0
        )
    assert e.value.code == grpc.StatusCode.UNAVAILABLE
    # Plaintext to a TLS server: nothing either.
    with pytest.raises(footfall.FootfallError) as e:
        footfall.Client(server.address, auth_token=TOKEN, connect_timeout_s=1.0)
    assert e.value.code == grpc.StatusCode.UNAVAILABLE
