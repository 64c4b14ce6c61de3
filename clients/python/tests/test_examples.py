"""The example scripts of examples/python, run as a user runs them, against a live server."""

from __future__ import annotations

import json
import subprocess
import sys

from conftest import REPO

EXAMPLES = REPO / "examples" / "python"


def run(server, script, *args, timeout=60):
    argv = [sys.executable, str(EXAMPLES / script), *args, "-e", server.endpoint,
            "--no-multicast-scouting"]
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout, cwd=REPO)


def test_planner_client_json_summary_and_error(server):
    out = run(server, "planner_client.py", "--model", "cv", "--format", "json")
    assert out.returncode == 0, out.stderr
    forecast = json.loads(out.stdout)
    assert forecast["request_id"] == "crossing-1" and forecast["model"]["name"] == "cv"
    assert [len(a["samples"]) for a in forecast["agents"]] == [20] * 4
    out = run(server, "planner_client.py", "--modes", "3")
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("forecast crossing-1 by default ")
    assert "    mode 1: confidence " in out.stdout
    out = run(server, "planner_client.py", "--model", "nosuch")
    assert out.returncode == 1 and "unknown_model" in out.stderr, out.stderr


def test_stream_client_prints_a_forecast_per_frame(server):
    out = run(server, "stream_client.py", "--model", "cv", "--frames", "6", "--rate", "20",
              "--stream", "examples-test")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert len(lines) == 6, out.stdout
    assert all(line.startswith("forecast examples-test/") and " by cv: east -> (" in line
               for line in lines), out.stdout
    out = run(server, "stream_client.py", "--model", "nosuch", "--frames", "2",
              "--stream", "examples-test-bad")
    assert out.returncode == 1 and "unknown_model" in out.stdout, out.stdout


def test_label_client_prints_the_pairs_of_an_agent(server):
    out = run(server, "label_client.py", "--calculus", "b", "--ids", "ped-east")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("QTC_B threshold") and len(lines) == 1 + 6, out.stdout
    assert all("ped-east" in line for line in lines[1:])
    out = run(server, "label_client.py", "--threshold", "-1")
    assert out.returncode == 1 and "bad_request" in out.stderr, out.stderr
