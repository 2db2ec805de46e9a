"""IEA Wind Task 37 case study 1, a benchmark no one here wrote: `wakesteer aep` with the
`iea37` variant, config/turbines/iea37_335mw.yaml and config/sites/iea37.yaml reproduces the
case study's reference AEPs for its 16-, 36- and 64-turbine layouts, total and per direction
bin, read from PyWake's copy of its files (`scripts/iea37.py` writes the layouts). Then the
same deficit beyond the case study, yawed and at other speeds and directions, against
PyWake 2.6.20's IEA37SimpleBastankhahGaussianDeficit live, with Jiménez deflection, in
both its wind farm models (they agree here: the deficit reads the free stream and a
constant ct, so the order turbines are visited in does not matter)."""
import json
import subprocess
import sys

import numpy as np
import pytest
from py_wake.deficit_models import IEA37SimpleBastankhahGaussianDeficit
from py_wake.deflection_models import JimenezWakeDeflection
from py_wake.examples.data.iea37 import IEA37_WindTurbines
from py_wake.site import UniformSite
from py_wake.superposition_models import SquaredSum
from py_wake.wind_farm_models import All2AllIterative, PropagateDownwind

from conftest import ROOT

SCRIPT = ROOT / "scripts" / "iea37.py"
sys.path.insert(0, str(ROOT / "scripts"))
import iea37  # noqa: E402  (the script's reader of the case study's files)


@pytest.fixture(scope="module")
def layouts(tmp_path_factory):
    out = tmp_path_factory.mktemp("iea37")
    subprocess.run([sys.executable, str(SCRIPT), "--out", str(out)], check=True, capture_output=True)
    return out


@pytest.mark.parametrize("n", iea37.SIZES)
def test_the_case_studys_reference_aeps_total_and_per_direction(wakesteer, layouts, n):
    mine = iea37.aep(wakesteer, str(layouts / f"iea37_{n}.yaml"))
    _, _, total, binned = iea37.case_study(n)
    assert mine["flow_cases"] == 16
    np.testing.assert_allclose(mine["aep_gwh"] * 1e3, total, rtol=1e-6)
    np.testing.assert_allclose([s["aep_gwh"] * 1e3 for s in mine["sectors"]], binned, rtol=1e-6)
    assert [s["direction"] for s in mine["sectors"]] == [22.5 * i for i in range(16)]


@pytest.mark.parametrize("model", [PropagateDownwind, All2AllIterative])
def test_the_deficit_yawed_matches_pywake_live(wakesteer, model):
    x, y, _, _ = iea37.case_study(16)
    rng = np.random.default_rng(7)
    winds = [(9.8, 270.0), (7.0, 0.0), (12.0, 191.0)]
    yaws = rng.uniform(-25, 25, size=(len(winds), len(x)))
    cases = [{"id": f"c{i}", "variant": "iea37", "ws": ws, "wd": wd, "ti": 0.075,
              "x": list(map(float, x)), "y": list(map(float, y)), "yaw": list(map(float, yaw))}
             for i, ((ws, wd), yaw) in enumerate(zip(winds, yaws))]
    out = subprocess.run([wakesteer, "farm-power", "--turbine", str(ROOT / "config" / "turbines" / "iea37_335mw.yaml"),
                          "--cases", "-"], input=json.dumps({"cases": cases}), capture_output=True, text=True, check=True)
    mine = json.loads(out.stdout)["cases"]
    wfm = model(UniformSite(p_wd=[1], ti=0.075), IEA37_WindTurbines(),
                wake_deficitModel=IEA37SimpleBastankhahGaussianDeficit(), superpositionModel=SquaredSum(),
                deflectionModel=JimenezWakeDeflection())
    for case, (ws, wd), yaw in zip(mine, winds, yaws):
        sim = wfm(x, y, wd=wd, ws=ws, yaw=yaw, tilt=0)
        np.testing.assert_allclose(case["ws_eff"], sim.WS_eff.values.ravel(), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(case["power"], sim.Power.values.ravel(), rtol=1e-7, atol=1e-3)
