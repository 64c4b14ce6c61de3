#!/usr/bin/env bash
# The Python package's tests as CI runs them: a fresh venv (under $TMPDIR, removed after), the
# package installed into it from this checkout with its test extras (pytest, jsonschema) and
# flit_core (for the wheel test's `pip wheel --no-build-isolation`), then pytest on
# clients/python/tests against neurosym-server from $NEUROSYM_SERVER_BIN or
# ${CARGO_TARGET_DIR:-target}/release (build it first: cargo build --release -p neurosym-server).
# Exit status: pytest's (0 only when every test passed).
# Usage: clients/python/ci.sh [pytest args...]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
work="$(mktemp -d "${TMPDIR:-/tmp}/neurosym-py.XXXXXX")"
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
py="$work/venv/bin/python"
"$py" -m pip install --quiet --upgrade pip
"$py" -m pip install --quiet "flit_core>=3.12,<4" "$here[test]"
export NEUROSYM_SERVER_BIN="${NEUROSYM_SERVER_BIN:-${CARGO_TARGET_DIR:-$root/target}/release/neurosym-server}"
cd "$here"
"$py" -m pytest -q "$@"
