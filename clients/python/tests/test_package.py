"""The package as a user gets it: the wheel builds from the checkout, installs in a fresh venv
with its dependencies from the index, and the documented 10-line example works from there; its
zenoh pin is the server's release."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import venv

import pytest
from conftest import REPO

PACKAGE = REPO / "clients" / "python"
README_EXAMPLE = REPO / "docs" / "client.md"


def pinned(text: str, pattern: str) -> str:
    found = re.search(pattern, text)
    assert found, pattern
    return found.group(1)


def test_zenoh_pin_is_the_servers_release():
    cargo = (REPO / "Cargo.toml").read_text()
    rust = pinned(cargo, r'\nzenoh = \{ version = "=([0-9.]+)"')
    python = pinned((PACKAGE / "pyproject.toml").read_text(), r'"eclipse-zenoh==([0-9.]+)"')
    assert python == rust


def ten_line_example() -> str:
    """The Python example of docs/client.md (between its two ``<!-- python-example -->``)."""
    text = README_EXAMPLE.read_text()
    block = text.split("<!-- python-example -->", 2)[1]
    return block.split("```python", 1)[1].split("```", 1)[0]


def test_docs_example_is_ten_lines():
    lines = [line for line in ten_line_example().strip().splitlines() if line.strip()]
    assert len(lines) <= 10, lines


@pytest.mark.skipif(os.environ.get("NEUROSYM_SKIP_WHEEL") == "1",
                    reason="NEUROSYM_SKIP_WHEEL=1 (the CI step runs it)")
def test_wheel_installs_in_a_fresh_venv_and_the_example_runs(server, tmp_path):
    dist = tmp_path / "dist"
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-build-isolation", "--no-deps", "-w",
         str(dist), str(PACKAGE)], capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr
    [wheel] = list(dist.glob("neurosym_client-*.whl"))
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    install = subprocess.run([str(py), "-m", "pip", "install", "--quiet", str(wheel)],
                             capture_output=True, text=True, timeout=600)
    assert install.returncode == 0, install.stderr
    script = tmp_path / "example.py"
    code = ten_line_example()
    default = "neurosym.Client.connect()"
    assert default in code
    script.write_text(code.replace(
        default, f"neurosym.Client.connect(connect=[{server.endpoint!r}], "
                 "multicast_scouting=False)"))
    out = subprocess.run([str(py), str(script)], capture_output=True, text=True, timeout=120,
                         cwd=REPO)
    assert out.returncode == 0, out.stderr
    assert "ped-east" in out.stdout and "(20, 12, 2)" in out.stdout, out.stdout
    # it ran the installed package, not the checkout's sources
    where = subprocess.run([str(py), "-c", "import neurosym; print(neurosym.__file__)"],
                           capture_output=True, text=True, cwd=tmp_path)
    assert str(env_dir) in where.stdout, where.stdout
