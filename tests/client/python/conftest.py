"""A real footfall-server for the Python client's tests: started on 127.0.0.1:0, its address read
from its "listening on ADDR" line, killable and restartable on the same port.

FOOTFALL_BIN_DIR (set by ctest) names build/bin; the package comes from PYTHONPATH=build/python.
"""

from __future__ import annotations

import os
import pathlib
import re
import signal
import subprocess
import time
from typing import Optional

import pytest

BIN_DIR = pathlib.Path(
    os.environ.get("FOOTFALL_BIN_DIR", pathlib.Path(__file__).parents[3] / "build" / "bin")
)


class ServerProcess:
    """footfall-server as a child process; its output goes to a file (never a pipe that fills)."""

    def __init__(self, tmp: pathlib.Path, extra_args: tuple[str, ...] = ()) -> None:
        self.tmp = tmp
        self.extra_args = list(extra_args)
        self.address = ""
        self.process: Optional[subprocess.Popen] = None
        self.starts = 0
        self.start("127.0.0.1:0")

    def start(self, listen: str) -> bool:
        self.starts += 1
        log = self.tmp / f"server-{self.starts}.log"
        with open(log, "w") as out:
            self.process = subprocess.Popen(
                [
                    str(BIN_DIR / "footfall-server"),
                    "--listen",
                    listen,
                    "--asset-root",
                    str(self.tmp),
                    "--threads",
                    "2",
                    *self.extra_args,
                ],
                stdout=out,
                stderr=subprocess.STDOUT,
            )
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            match = re.search(r"listening on (\S+)\n", log.read_text())
            if match:
                self.address = match.group(1)
                return True
            if self.process.poll() is not None:
                return False
            time.sleep(0.01)
        return False

    def kill(self) -> None:
        """Ends the server at once, as a crash would."""
        if self.process and self.process.poll() is None:
            self.process.send_signal(signal.SIGKILL)
            self.process.wait()

    def restart(self) -> bool:
        self.kill()
        for _ in range(50):  # the kernel may hold the port a moment
            if self.start(self.address):
                return True
            time.sleep(0.05)
        return False

    def log(self) -> str:
        return (self.tmp / f"server-{self.starts}.log").read_text()


@pytest.fixture()
def server(tmp_path: pathlib.Path):
    """A fresh server (with the demo level) for one test."""
    s = ServerProcess(tmp_path)
    assert s.address, "footfall-server did not start"
    yield s
    s.kill()


@pytest.fixture()
def make_server(tmp_path: pathlib.Path):
    """A server with extra flags: make_server("--auth-token-file", path)."""
    started: list[ServerProcess] = []

    def make(*args: str) -> ServerProcess:
        s = ServerProcess(tmp_path, args)
        assert s.address, f"footfall-server did not start: {s.log()}"
        started.append(s)
        return s

    yield make
    for s in started:
        s.kill()
