"""Fixtures shared by the Python peers' tests: the wakesteer binary under test."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def wakesteer() -> str:
    """The binary under test: $WAKESTEER_BIN, or the debug build of this checkout."""
    path = pathlib.Path(os.environ.get("WAKESTEER_BIN", ROOT / "target" / "debug" / "wakesteer"))
    if not path.is_file():
        pytest.fail(f"no wakesteer binary at {path}: run `cargo build --bins` or set WAKESTEER_BIN")
    return str(path)
