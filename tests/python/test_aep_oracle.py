"""`wakesteer aep` against PyWake 2.6.20's `aep()` run live: Horns Rev 1 on its site file
(PyWake's Hornsrev1Site), total and per sector, with and without wakes; a site of our own
with a TI per sector (PyWake reads it linearly between sectors) and a part of the speed range. Directions every 10° keep PyWake's
share of CI short; `scripts/bench_aep.py` compares every degree. Also Crespo-Hernández's added
turbulence."""
import json
import subprocess

import numpy as np
import pytest
import xarray as xr
import yaml
from py_wake.deficit_models import BastankhahGaussianDeficit, NiayifarGaussianDeficit
from py_wake.deflection_models import JimenezWakeDeflection
from py_wake.examples.data.hornsrev1 import V80, Hornsrev1Site
from py_wake.rotor_avg_models import GQGridRotorAvg
from py_wake.site import UniformSite, UniformWeibullSite
from py_wake.superposition_models import SquaredSum
from py_wake.wind_farm_models import PropagateDownwind

from conftest import ROOT

LAYOUT = ROOT / "config" / "layouts" / "hornsrev1.yaml"
SITE = ROOT / "config" / "sites" / "hornsrev1.yaml"


def pywake(site, variant, rotor_average):
    kw = {"rotorAvgModel": GQGridRotorAvg(4, 4)} if rotor_average == "gq4x4" else {}
    deficit = (NiayifarGaussianDeficit(use_effective_ti=False, **kw) if variant == "niayifar"
               else BastankhahGaussianDeficit(**kw))
    return PropagateDownwind(site, V80(), wake_deficitModel=deficit, superpositionModel=SquaredSum(),
                             deflectionModel=JimenezWakeDeflection())


def hornsrev1_xy():
    turbines = yaml.safe_load(LAYOUT.read_text())["turbines"]
    return [t["x"] for t in turbines], [t["y"] for t in turbines]


def ours(wakesteer, *args):
    out = subprocess.run([wakesteer, "aep", "--layout", str(LAYOUT), "--json", *args],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def compare(mine, sim, sector_count):
    """Totals and each sector's sum over its nearest directions, to 1e-6 relative."""
    for key, with_wake_loss in [("aep_gwh", True), ("aep_no_wake_gwh", False)]:
        aep_l = sim.aep(with_wake_loss=with_wake_loss).sum(["wt", "ws"]).values
        np.testing.assert_allclose(mine[key], aep_l.sum(), rtol=1e-6, err_msg=key)
        width = 360 / sector_count
        sector = np.floor(sim.wd.values / width + 0.5).astype(int) % sector_count
        expected = np.bincount(sector, weights=aep_l, minlength=sector_count)
        got = [s[key] for s in mine["sectors"]]
        np.testing.assert_allclose(got, expected, rtol=1e-6, err_msg=f"sectors' {key}")


def test_hornsrev1_aep_matches_pywake(wakesteer):
    mine = ours(wakesteer, "--site", str(SITE), "--wd-step", "10")
    x, y = hornsrev1_xy()
    sim = pywake(Hornsrev1Site(), "niayifar", "gq4x4")(x, y, wd=np.arange(0, 360, 10),
                                                        ws=np.arange(3, 26), yaw=0, tilt=0)
    compare(mine, sim, 12)
    assert mine["flow_cases"] == 36 * 23
    assert 0 < mine["aep_gwh"] < mine["aep_no_wake_gwh"]


def test_hornsrev1_aep_with_added_turbulence_matches_pywake(wakesteer):
    """--turbulence crespo-hernandez against PyWake's CrespoHernandez() with Niayifar's
    expansion from the effective TI."""
    from py_wake.turbulence_models import CrespoHernandez
    mine = ours(wakesteer, "--site", str(SITE), "--wd-step", "10", "--turbulence", "crespo-hernandez")
    x, y = hornsrev1_xy()
    wfm = PropagateDownwind(Hornsrev1Site(), V80(),
                            wake_deficitModel=NiayifarGaussianDeficit(rotorAvgModel=GQGridRotorAvg(4, 4)),
                            superpositionModel=SquaredSum(), deflectionModel=JimenezWakeDeflection(),
                            turbulenceModel=CrespoHernandez())
    sim = wfm(x, y, wd=np.arange(0, 360, 10), ws=np.arange(3, 26), yaw=0, tilt=0)
    compare(mine, sim, 12)
    plain = ours(wakesteer, "--site", str(SITE), "--wd-step", "10")
    assert mine["aep_gwh"] > plain["aep_gwh"] * 1.01, "wakes recover faster in added turbulence"


def test_per_sector_ti_and_part_of_the_speeds_match_pywake(wakesteer, tmp_path):
    rng = np.random.default_rng(3)
    frequency, a = rng.uniform(1, 10, 8), rng.uniform(7, 11, 8)
    k, ti = rng.uniform(1.8, 2.8, 8), rng.uniform(0.05, 0.15, 8)
    site = tmp_path / "site.yaml"
    site.write_text(yaml.safe_dump({
        "name": "eight sectors", "ti": ti.tolist(),
        "sectors": {"frequency": frequency.tolist(), "weibull_a": a.tolist(), "weibull_k": k.tolist()}}))
    mine = ours(wakesteer, "--site", str(site), "--wd-step", "15", "--ws", "4..12",
                "--variant", "bastankhah", "--rotor-average", "centre")
    x, y = hornsrev1_xy()
    pw_site = UniformWeibullSite(frequency / frequency.sum(), a, k, ti=xr.DataArray(ti, dims="wd"))
    sim = pywake(pw_site, "bastankhah", "centre")(x, y, wd=np.arange(0, 360, 15), ws=np.arange(4, 13),
                                                  yaw=0, tilt=0)
    compare(mine, sim, 8)


def test_ti_over_speed_matches_pywake(wakesteer, tmp_path):
    """A site whose TI falls with speed: PyWake reads it linearly between the points, and so
    every speed of a direction is its own flow case for the wake's expansion."""
    site = tmp_path / "site.yaml"
    ws_points, ti_points = [3.0, 10.0, 25.0], [0.16, 0.09, 0.07]
    site.write_text(yaml.safe_dump({
        "name": "falling TI", "ti": {"ws": ws_points, "ti": ti_points},
        "sectors": {"frequency": [1.0, 2.0, 3.0, 4.0], "weibull_a": [9.0, 9.5, 10.0, 10.5],
                    "weibull_k": [2.0, 2.2, 2.4, 2.6]}}))
    mine = ours(wakesteer, "--site", str(site), "--wd-step", "30", "--ws", "4..14")
    x, y = hornsrev1_xy()
    pw_site = UniformWeibullSite(np.array([1.0, 2.0, 3.0, 4.0]) / 10, [9.0, 9.5, 10.0, 10.5], [2.0, 2.2, 2.4, 2.6],
                                 ti=xr.DataArray(ti_points, coords=[("ws", ws_points)]))
    sim = pywake(pw_site, "niayifar", "gq4x4")(x, y, wd=np.arange(0, 360, 30), ws=np.arange(4, 15),
                                               yaw=0, tilt=0)
    compare(mine, sim, 4)


def test_ti_override_matches_pywake(wakesteer):
    mine = ours(wakesteer, "--site", str(SITE), "--wd-step", "30", "--ti", "0.06")
    x, y = hornsrev1_xy()
    sim = pywake(Hornsrev1Site(ti=0.06), "niayifar", "gq4x4")(x, y, wd=np.arange(0, 360, 30),
                                                              ws=np.arange(3, 26), yaw=0, tilt=0)
    compare(mine, sim, 12)


def test_a_wind_time_series_matches_pywakes_time_mode(wakesteer, tmp_path):
    """A CSV site: each row an equal share of the year, each row's TI its own; per sector,
    the rows nearest each of twelve 30° sectors."""
    rng = np.random.default_rng(5)
    n = 40
    ws, wd, ti = rng.uniform(4, 14, n), rng.uniform(0, 360, n), rng.uniform(0.05, 0.12, n)
    series = tmp_path / "wind.csv"
    series.write_text("t,speed,direction,ti\n" + "".join(
        f"{600 * k},{float(ws[k])!r},{float(wd[k])!r},{float(ti[k])!r}\n" for k in range(n)))
    mine = ours(wakesteer, "--site", str(series))
    x, y = hornsrev1_xy()
    sim = pywake(UniformSite(p_wd=[1], ti=0.1), "niayifar", "gq4x4")(x, y, wd=wd, ws=ws, TI=ti, time=True,
                                                                     yaw=0, tilt=0)
    share = 24 * 365 * 1e-9 / n
    power = sim.Power.values.sum(axis=0)
    free = V80().power(ws) * len(x)
    sector = np.floor(wd / 30 + 0.5).astype(int) % 12
    for key, values in [("aep_gwh", power), ("aep_no_wake_gwh", free)]:
        np.testing.assert_allclose(mine[key], values.sum() * share, rtol=1e-6, err_msg=key)
        np.testing.assert_allclose([s[key] for s in mine["sectors"]],
                                   np.bincount(sector, weights=values * share, minlength=12), rtol=1e-6)
    assert mine["flow_cases"] == n


@pytest.mark.parametrize("args, message", [
    (["--wd-step", "7"], "does not divide 360"),
    (["--ws", "12..4"], "runs backwards"),
    (["--ti", "1.5"], "invalid ti"),
])
def test_bad_flow_cases_are_refused_by_name(wakesteer, args, message):
    out = subprocess.run([wakesteer, "aep", "--site", str(SITE), *args], capture_output=True, text=True)
    assert out.returncode != 0 and message in out.stderr, out.stderr
