"""`wakesteer farm-power` against PyWake 2.6.20 run live, on random farms the golden files
do not contain: both variants, both rotor averages, UTM-sized offsets, random yaw."""
import json
import pathlib
import subprocess

import numpy as np
import pytest
from py_wake.deficit_models import BastankhahGaussianDeficit, NiayifarGaussianDeficit
from py_wake.deflection_models import JimenezWakeDeflection
from py_wake.examples.data.hornsrev1 import V80
from py_wake.rotor_avg_models import GQGridRotorAvg
from py_wake.site import UniformSite
from py_wake.superposition_models import SquaredSum
from py_wake.wind_farm_models import PropagateDownwind



def pywake(variant, rotor_average):
    kw = {"rotorAvgModel": GQGridRotorAvg(4, 4)} if rotor_average == "gq4x4" else {}
    deficit = (NiayifarGaussianDeficit(use_effective_ti=False, **kw) if variant == "niayifar"
               else BastankhahGaussianDeficit(**kw))
    return PropagateDownwind(UniformSite(p_wd=[1], ti=0.1), V80(), wake_deficitModel=deficit,
                             superpositionModel=SquaredSum(), deflectionModel=JimenezWakeDeflection())


def random_cases(seed, count):
    rng = np.random.default_rng(seed)
    cases = []
    while len(cases) < count:
        n = int(rng.integers(2, 30))
        xy = rng.uniform(0, 4000, size=(n, 2))
        d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        if np.min(d + np.eye(n) * 1e9) < 160:
            continue
        if rng.random() < 0.3:
            xy += [4.2e5, 6.1e6]
        k = len(cases)
        cases.append({
            "id": f"live{k}", "variant": ["bastankhah", "niayifar"][k % 2],
            "rotor_average": ["centre", "gq4x4"][(k // 2) % 2],
            "ws": float(rng.uniform(4, 16)), "wd": float(rng.uniform(0, 360)),
            "ti": float(rng.uniform(0.04, 0.2)), "x": xy[:, 0].tolist(), "y": xy[:, 1].tolist(),
            "yaw": rng.uniform(-30, 30, n).tolist(),
        })
    return cases


@pytest.mark.parametrize("seed", [11, 12])
def test_farm_power_matches_pywake_live(seed, wakesteer):
    cases = random_cases(seed, 12)
    out = subprocess.run([wakesteer, "farm-power", "--cases", "-"], input=json.dumps({"cases": cases}),
                         capture_output=True, text=True, check=True)
    ours = json.loads(out.stdout)["cases"]
    for case, mine in zip(cases, ours):
        sim = pywake(case["variant"], case["rotor_average"])(
            case["x"], case["y"], wd=case["wd"], ws=case["ws"], TI=case["ti"], yaw=case["yaw"], tilt=0)
        power = sim.Power.values.ravel()
        ws_eff = sim.WS_eff.values.ravel()
        np.testing.assert_allclose(mine["power"], power, rtol=1e-7, atol=1e-3, err_msg=case["id"])
        np.testing.assert_allclose(mine["ws_eff"], ws_eff, rtol=1e-7, err_msg=case["id"])
        assert abs(mine["farm_power"] - power.sum()) <= 1e-7 * power.sum()


@pytest.mark.parametrize("rotor_average", ["centre", "gq4x4"])
def test_case_table_matches_pywake_time_series(rotor_average, wakesteer, tmp_path):
    """`farm-power --series` on Horns Rev 1 against one PyWake time-series call: 40 rows of
    mixed winds and random yaw, every per-turbine output."""
    from py_wake.examples.data.hornsrev1 import wt_x, wt_y
    rng = np.random.default_rng(7)
    rows = 40
    ws = rng.choice([6.0, 8.0, 11.0], rows)
    wd = rng.choice([222.0, 270.0, 271.5], rows)
    ti = np.where(rng.random(rows) < 0.5, 0.06, 0.1)
    yaw = rng.uniform(-30, 30, size=(rows, len(wt_x)))
    ids = [f"WT{i + 1:02d}" for i in range(len(wt_x))]
    table = tmp_path / "cases.csv"
    with open(table, "w") as f:
        f.write(",".join(["id", "ws", "wd", "ti"] + ids) + "\n")
        for r in range(rows):
            f.write(",".join([f"r{r}"] + [repr(float(v)) for v in [ws[r], wd[r], ti[r], *yaw[r]]]) + "\n")
    out = subprocess.run([wakesteer, "farm-power", "--series", str(table), "--layout",
                          "config/layouts/hornsrev1.yaml", "--rotor-average", rotor_average,
                          "--per-turbine"], capture_output=True, text=True, check=True,
                         cwd=pathlib.Path(__file__).resolve().parents[2])
    header, *lines = out.stdout.splitlines()
    columns = header.split(",")
    assert [line.split(",")[0] for line in lines] == [f"r{r}" for r in range(rows)]
    ours = np.array([[float(v) for v in line.split(",")[1:]] for line in lines])
    get = lambda name: ours[:, [columns.index(f"{name}_{t}") - 1 for t in ids]]
    kw = {"rotorAvgModel": GQGridRotorAvg(4, 4)} if rotor_average == "gq4x4" else {}
    wfm = PropagateDownwind(UniformSite(p_wd=[1], ti=0.1), V80(),
                            wake_deficitModel=NiayifarGaussianDeficit(use_effective_ti=False, **kw),
                            superpositionModel=SquaredSum(), deflectionModel=JimenezWakeDeflection())
    sim = wfm(wt_x, wt_y, wd=wd, ws=ws, TI=ti, yaw=yaw.T, tilt=0, time=True)
    np.testing.assert_allclose(get("power"), sim.Power.values.T, rtol=1e-7, atol=1e-3)
    np.testing.assert_allclose(get("ws_eff"), sim.WS_eff.values.T, rtol=1e-7)
    np.testing.assert_allclose(get("ct"), sim.CT.values.T, rtol=1e-7)
    farm = ours[:, columns.index("farm_power") - 1]
    np.testing.assert_allclose(farm, sim.Power.values.sum(axis=0), rtol=1e-7)


@pytest.mark.parametrize("seed", [21, 22])
def test_crespo_hernandez_matches_pywake_live(seed, wakesteer):
    """Added turbulence: `"turbulence": "crespo_hernandez"` against PyWake's
    `CrespoHernandez()` with Niayifar's expansion from the effective TI, on 12 random yawed
    farms per seed (both rotor averages, UTM-sized offsets) and Horns Rev 1 randomly yawed
    along two of its rows."""
    from py_wake.examples.data.hornsrev1 import wt_x, wt_y
    from py_wake.turbulence_models import CrespoHernandez
    rng = np.random.default_rng(seed)
    # Random farms are sparse; Horns Rev 1 in its rows' directions is where wakes pile up.
    cases = random_cases(seed, 12) + [
        {"id": f"hr1_{wd}_{ra}", "rotor_average": ra, "ws": 8.0, "wd": wd, "ti": 0.06,
         "x": list(map(float, wt_x)), "y": list(map(float, wt_y)),
         "yaw": rng.uniform(-30, 30, len(wt_x)).tolist()}
        for wd in (270.0, 222.0) for ra in ("centre", "gq4x4")]
    for case in cases:
        case["variant"], case["turbulence"] = "niayifar", "crespo_hernandez"
    out = subprocess.run([wakesteer, "farm-power", "--cases", "-"], input=json.dumps({"cases": cases}),
                         capture_output=True, text=True, check=True)
    ours = json.loads(out.stdout)["cases"]
    for case, mine in zip(cases, ours):
        kw = {"rotorAvgModel": GQGridRotorAvg(4, 4)} if case["rotor_average"] == "gq4x4" else {}
        wfm = PropagateDownwind(UniformSite(p_wd=[1], ti=0.1), V80(),
                                wake_deficitModel=NiayifarGaussianDeficit(use_effective_ti=True, **kw),
                                superpositionModel=SquaredSum(), deflectionModel=JimenezWakeDeflection(),
                                turbulenceModel=CrespoHernandez())
        sim = wfm(case["x"], case["y"], wd=case["wd"], ws=case["ws"], TI=case["ti"], yaw=case["yaw"], tilt=0)
        power = sim.Power.values.ravel()
        np.testing.assert_allclose(mine["power"], power, rtol=1e-7, atol=1e-3, err_msg=case["id"])
        np.testing.assert_allclose(mine["ws_eff"], sim.WS_eff.values.ravel(), rtol=1e-7, err_msg=case["id"])
        np.testing.assert_allclose(mine["ct"], sim.CT.values.ravel(), rtol=1e-7, err_msg=case["id"])
        assert abs(mine["farm_power"] - power.sum()) <= 1e-7 * power.sum()
