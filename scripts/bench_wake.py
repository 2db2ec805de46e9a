"""Wake simulator against PyWake 2.6.20 on Horns Rev 1, in one run.

Reads wakesteer's criterion estimates (run `cargo bench --bench wake` first; scripts/bench.sh
does both), times PyWake on the same cases (single call and time-series mode with 200 yaw
vectors), checks that both give the same farm power, and prints the ratios.
"""
import json
import os
import subprocess
import sys
import time

import numpy as np
from py_wake.deficit_models import BastankhahGaussianDeficit, NiayifarGaussianDeficit
from py_wake.deflection_models import JimenezWakeDeflection
from py_wake.examples.data.hornsrev1 import V80, wt_x, wt_y
from py_wake.rotor_avg_models import GQGridRotorAvg
from py_wake.turbulence_models import CrespoHernandez
from py_wake.site import UniformSite
from py_wake.superposition_models import SquaredSum
from py_wake.wind_farm_models import PropagateDownwind

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WS, WD, TI = 8.0, 270.0, 0.06


def pywake_model(rotor_average, variant="niayifar", turbulence=False):
    kw = {"rotorAvgModel": GQGridRotorAvg(4, 4)} if rotor_average == "gq4x4" else {}
    if variant == "niayifar":
        deficit = NiayifarGaussianDeficit(use_effective_ti=turbulence, **kw)
    else:
        deficit = BastankhahGaussianDeficit(**kw)
    return PropagateDownwind(UniformSite(p_wd=[1], ti=TI), V80(), wake_deficitModel=deficit,
                             superpositionModel=SquaredSum(), deflectionModel=JimenezWakeDeflection(),
                             turbulenceModel=CrespoHernandez() if turbulence else None)


def cpu_median(fn, repeats):
    samples = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        samples.append(time.process_time() - t0)
    return float(np.median(samples))


def criterion_ns(group, name):
    path = os.path.join(ROOT, "target", "criterion", group, name, "new", "estimates.json")
    with open(path) as f:
        return json.load(f)["median"]["point_estimate"]


def wakesteer_farm_power(yaw, rotor_average, turbulence="none"):
    cases = {"cases": [{"id": f"b{i}", "variant": "niayifar", "ws": WS, "wd": WD, "ti": TI,
                        "rotor_average": rotor_average, "turbulence": turbulence, "x": list(map(float, wt_x)),
                        "y": list(map(float, wt_y)), "yaw": list(map(float, row))}
                       for i, row in enumerate(yaw)]}
    exe = os.path.join(ROOT, "target", "release", "wakesteer")
    out = subprocess.run([exe, "farm-power", "--cases", "-"], input=json.dumps(cases),
                         capture_output=True, text=True, check=True).stdout
    return np.array([c["farm_power"] for c in json.loads(out)["cases"]])


def main():
    rng = np.random.default_rng(1)
    n = len(wt_x)
    batch = rng.uniform(-30, 30, size=(200, n))
    report = {}
    for ra in ["centre", "gq4x4"]:
        wfm = pywake_model(ra)
        one = lambda: wfm(wt_x, wt_y, wd=WD, ws=WS, TI=TI, yaw=batch[0], tilt=0)
        one()  # warm caches
        single_s = cpu_median(one, 15)
        ts = lambda: wfm(wt_x, wt_y, wd=np.full(200, WD), ws=np.full(200, WS), TI=np.full(200, TI),
                         yaw=batch.T, tilt=0, time=True)
        res = ts()
        batch_s = cpu_median(ts, 3)
        py_farm = res.Power.values.sum(axis=0)
        ours_farm = wakesteer_farm_power(batch, ra)
        rel = float(np.max(np.abs(ours_farm - py_farm) / py_farm))
        ws_single_ns = criterion_ns(f"hornsrev1_{ra}", "evaluate_1_random_yaw")
        ws_batch_ns = criterion_ns(f"hornsrev1_{ra}", "batch_200")
        report[ra] = {
            "pywake_single_cpu_ms": single_s * 1e3,
            "pywake_batch200_evals_per_s": 200 / batch_s,
            "wakesteer_single_us": ws_single_ns / 1e3,
            "wakesteer_batch200_evals_per_s": 200 / (ws_batch_ns * 1e-9),
            "single_speedup": single_s / (ws_single_ns * 1e-9),
            "batch_speedup": (200 / (ws_batch_ns * 1e-9)) / (200 / batch_s),
            "max_rel_farm_power_diff_200_random_yaw": rel,
        }
    # Crespo-Hernández's added turbulence, gq4x4: the batch only.
    wfm = pywake_model("gq4x4", turbulence=True)
    ts = lambda: wfm(wt_x, wt_y, wd=np.full(200, WD), ws=np.full(200, WS), TI=np.full(200, TI),
                     yaw=batch.T, tilt=0, time=True)
    res = ts()
    batch_s = cpu_median(ts, 3)
    ours_farm = wakesteer_farm_power(batch, "gq4x4", "crespo_hernandez")
    py_farm = res.Power.values.sum(axis=0)
    ws_batch_ns = criterion_ns("hornsrev1_gq4x4_crespo_hernandez", "batch_200")
    report["gq4x4_crespo_hernandez"] = {
        "pywake_batch200_evals_per_s": 200 / batch_s,
        "wakesteer_batch200_evals_per_s": 200 / (ws_batch_ns * 1e-9),
        "batch_speedup": (200 / (ws_batch_ns * 1e-9)) / (200 / batch_s),
        "max_rel_farm_power_diff_200_random_yaw": float(np.max(np.abs(ours_farm - py_farm) / py_farm)),
    }
    print(json.dumps(report, indent=2))
    print()
    print(f"{'rotor':<7} {'PyWake 1 call':>14} {'wakesteer 1':>12} {'ratio':>8} "
          f"{'PyWake batch/s':>15} {'wakesteer batch/s':>18} {'ratio':>8} {'max rel diff':>13}")
    for ra, r in report.items():
        if "pywake_single_cpu_ms" not in r:
            print(f"{ra}: PyWake batch {r['pywake_batch200_evals_per_s']:.0f}/s, wakesteer batch "
                  f"{r['wakesteer_batch200_evals_per_s']:.0f}/s, {r['batch_speedup']:.0f}x, max rel diff "
                  f"{r['max_rel_farm_power_diff_200_random_yaw']:.1e}")
            continue
        print(f"{ra:<7} {r['pywake_single_cpu_ms']:>11.1f} ms {r['wakesteer_single_us']:>9.1f} us "
              f"{r['single_speedup']:>7.0f}x {r['pywake_batch200_evals_per_s']:>15.0f} "
              f"{r['wakesteer_batch200_evals_per_s']:>18.0f} {r['batch_speedup']:>7.0f}x "
              f"{r['max_rel_farm_power_diff_200_random_yaw']:>13.1e}")
    worst = max(r["max_rel_farm_power_diff_200_random_yaw"] for r in report.values())
    if worst > 1e-7:
        sys.exit(f"wakesteer and PyWake disagree: {worst:.2e}")


if __name__ == "__main__":
    main()
