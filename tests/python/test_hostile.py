"""Every bad input of tests/golden/hostile/ is refused clearly, within bounds, leaving nothing
behind (or, where the value is legitimate, answered sanely): one test per case."""
import pathlib

import pytest

import hostile

CASES = hostile.load_cases()


@pytest.fixture(scope="module")
def fixtures(wakesteer, tmp_path_factory):
    return hostile.Fixtures(wakesteer, tmp_path_factory.mktemp("fixtures"))


def test_the_suite_is_large():
    assert len(CASES) >= 100
    assert len({c.file for c in CASES}) >= 8


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_input(case, wakesteer, fixtures, tmp_path: pathlib.Path):
    result = hostile.run_case(case, wakesteer, fixtures, tmp_path)
    assert result.outcome == hostile.expected(case), result.detail
