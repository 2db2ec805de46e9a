#!/usr/bin/env bash
# Makes (or reuses) .venv with the Python peers that tests (`test`, the default) or
# benchmarks (`bench`) compare against, and prints the interpreter's path.
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:-test}"
venv=.venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv" >&2
fi
"$venv/bin/python" -m pip install -q --disable-pip-version-check -r "scripts/requirements-$kind.txt" >&2
echo "$PWD/$venv/bin/python"
