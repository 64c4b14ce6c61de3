"""Live neurosym servers on loopback for the package's tests.

The server binary is ``$NEUROSYM_SERVER_BIN``, else ``neurosym-server`` in
``$CARGO_TARGET_DIR/release`` or the checkout's ``target/release`` (``cargo build --release -p
neurosym-server``); a test that needs one fails (not skips) when it is missing, so CI cannot pass
without having run them. Each server listens on its own free port, with scouting off, and serves
the checkout's ``models/``.
"""

from __future__ import annotations

import os
import pathlib
import signal
import socket
import subprocess
import time

import pytest

import neurosym

REPO = pathlib.Path(__file__).resolve().parents[3]
SCENE = REPO / "examples" / "scene-crossing.json"


def server_binary() -> pathlib.Path:
    env = os.environ.get("NEUROSYM_SERVER_BIN")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "neurosym-server"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """One ``neurosym-server`` process listening on ``endpoint``."""

    def __init__(self, tmp: pathlib.Path, *extra: str, connect: list[str] = ()):
        binary = server_binary()
        if not binary.is_file():
            pytest.fail(f"{binary} missing: cargo build --release -p neurosym-server "
                        "(or set NEUROSYM_SERVER_BIN)")
        self.port = free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.log = tmp / f"server-{self.port}.log"
        args = [str(binary), "-l", self.endpoint, "--no-multicast-scouting",
                "--models-dir", str(REPO / "models"), *extra]
        for e in connect:
            args += ["-e", e]
        self.proc = subprocess.Popen(args, stdout=subprocess.DEVNULL,
                                     stderr=self.log.open("w"), cwd=REPO)
        self._wait_ready()

    def _wait_ready(self, timeout: float = 20.0) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                pytest.fail(f"server exited ({self.proc.returncode}):\n{self.log.read_text()}")
            try:
                with socket.create_connection(("127.0.0.1", self.port), timeout=0.2):
                    return
            except OSError:
                time.sleep(0.1)
        pytest.fail(f"server on {self.endpoint} not listening after {timeout} s")

    def kill(self, sig=signal.SIGKILL) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            self.proc.wait(timeout=10)

    def stop(self) -> None:
        self.kill(signal.SIGTERM)


def client_for(*servers: Server, **options) -> neurosym.Client:
    """A client connected to every server given, scouting off, discovery waited for."""
    client = neurosym.Client.connect(
        connect=[s.endpoint for s in servers], multicast_scouting=False,
        options=neurosym.ClientOptions(**options))
    assert client.wait_for_replicas(len(servers), 5.0) == len(servers)
    return client


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    s = Server(tmp_path_factory.mktemp("server"))
    yield s
    s.stop()


@pytest.fixture
def client(server):
    c = client_for(server)
    yield c
    c.close()


@pytest.fixture
def scene() -> dict:
    import json
    return json.loads(SCENE.read_text())
