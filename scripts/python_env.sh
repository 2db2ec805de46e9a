#!/usr/bin/env bash
# Makes (or reuses) .venv with the Python peers the tests and benchmarks compare against:
# PyWake and FLORIS as oracles. Prints the interpreter's path.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv" >&2
fi
"$venv/bin/python" -m pip install -q --disable-pip-version-check -r scripts/requirements.txt >&2
echo "$PWD/$venv/bin/python"
