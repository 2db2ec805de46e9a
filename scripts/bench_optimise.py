"""Yaw optimisers on Horns Rev 1 and a 45-turbine farm, with PyWake and FLORIS in the same run.

For each case: the paper-scale GA (200 x 500) and the fast optimisers through
`wakesteer optimise --json`; PyWake's batched evaluation rate for the same model; the
returned yaws re-evaluated in PyWake itself; and FLORIS 4.7's Serial-Refine on its own model.
"""
import contextlib
import io
import json
import os
import subprocess
import sys
import time

import numpy as np
from py_wake.deficit_models import NiayifarGaussianDeficit
from py_wake.deflection_models import JimenezWakeDeflection
from py_wake.examples.data.hornsrev1 import V80
from py_wake.rotor_avg_models import GQGridRotorAvg
from py_wake.site import UniformSite
from py_wake.superposition_models import SquaredSum
from py_wake.wind_farm_models import PropagateDownwind

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "target", "release", "wakesteer")
TI = 0.06


def read_layout(name):
    import yaml  # PyYAML comes with PyWake's dependencies
    with open(os.path.join(ROOT, "config", "layouts", name)) as f:
        doc = yaml.safe_load(f)
    return (np.array([t["x"] for t in doc["turbines"]]), np.array([t["y"] for t in doc["turbines"]]))


def wakesteer(layout, ws, wd, ra, *extra):
    cmd = [EXE, "optimise", "--layout", os.path.join(ROOT, "config", "layouts", layout), "--ws", str(ws),
           "--wd", str(wd), "--ti", str(TI), "--rotor-average", ra, "--json", *extra]
    return json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)


def pywake(ra):
    kw = {"rotorAvgModel": GQGridRotorAvg(4, 4)} if ra == "gq4x4" else {}
    return PropagateDownwind(UniformSite(p_wd=[1], ti=TI), V80(),
                             wake_deficitModel=NiayifarGaussianDeficit(use_effective_ti=False, **kw),
                             superpositionModel=SquaredSum(), deflectionModel=JimenezWakeDeflection())


def pywake_farm_power(wfm, x, y, ws, wd, yaw):
    return float(wfm(x, y, wd=wd, ws=ws, TI=TI, yaw=yaw, tilt=0).Power.values.sum())


def pywake_batch_rate(wfm, x, y, ws, wd):
    yaw = np.random.default_rng(0).uniform(-30, 30, size=(len(x), 200))
    t0 = time.process_time()
    wfm(x, y, wd=np.full(200, wd), ws=np.full(200, ws), TI=np.full(200, TI), yaw=yaw, tilt=0, time=True)
    return 200 / (time.process_time() - t0)


def floris_sr(x, y, ws, wd):
    from floris import FlorisModel
    from floris.optimization.yaw_optimization.yaw_optimizer_sr import YawOptimizationSR
    v80 = V80()
    speeds = np.arange(3.0, 25.01, 1.0)
    cfg = FlorisModel("defaults").core.as_dict()
    cfg["wake"]["model_strings"].update(velocity_model="gauss", deflection_model="jimenez",
                                        combination_model="sosfs")
    for key in ["enable_secondary_steering", "enable_yaw_added_recovery", "enable_transverse_velocities"]:
        cfg["wake"][key] = False
    cfg["solver"] = {"type": "turbine_grid", "turbine_grid_points": 1}
    cfg["flow_field"].update(wind_shear=0.0, wind_veer=0.0, reference_wind_height=70.0)
    cfg["farm"]["turbine_type"] = [{
        "turbine_type": "V80", "hub_height": 70.0, "rotor_diameter": 80.0, "TSR": 8.0,
        "power_thrust_table": {"ref_air_density": 1.225, "ref_tilt": 0.0,
                               "cosine_loss_exponent_yaw": 1.88, "cosine_loss_exponent_tilt": 1.88,
                               "wind_speed": speeds.tolist(), "power": (v80.power(speeds) / 1e3).tolist(),
                               "thrust_coefficient": v80.ct(speeds).tolist()}}]
    fm = FlorisModel(cfg)
    fm.set(layout_x=x, layout_y=y, wind_directions=[wd], wind_speeds=[ws], turbulence_intensities=[TI])
    t0 = time.process_time()
    with contextlib.redirect_stdout(io.StringIO()):  # FLORIS prints a line per turbine
        df = YawOptimizationSR(fm, minimum_yaw_angle=-30.0, maximum_yaw_angle=30.0, Ny_passes=[5, 4],
                               exclude_downstream_turbines=True).optimize()
    seconds = time.process_time() - t0
    row = df.iloc[0]
    return {"seconds_cpu": seconds, "gain": float(row.farm_power_opt / row.farm_power_baseline - 1)}


def main():
    cases = [("hornsrev1.yaml", ws, wd) for ws in (8, 10) for wd in (270, 222, 255)] + \
            [("grid45.yaml", 8, 270), ("grid45.yaml", 8, 255)]
    rows, worst_check = [], 0.0
    for layout, ws, wd in cases:
        x, y = read_layout(layout)
        ras = ["gq4x4", "centre"] if (layout, ws, wd) == ("hornsrev1.yaml", 8, 270) else ["gq4x4"]
        for ra in ras:
            ga = wakesteer(layout, ws, wd, ra, "--optimiser", "ga")
            fast = {o: wakesteer(layout, ws, wd, ra, "--optimiser", o, "--budget-seconds", "1")
                    for o in ["anytime", "serial-refine", "geometric"]}
            wfm = pywake(ra)
            py_rate = pywake_batch_rate(wfm, x, y, ws, wd)
            # Independent check: PyWake re-evaluates what wakesteer returned.
            for result in [ga, *fast.values()]:
                p = pywake_farm_power(wfm, x, y, ws, wd, np.array(result["yaw"]))
                p0 = pywake_farm_power(wfm, x, y, ws, wd, np.zeros(len(x)))
                worst_check = max(worst_check, abs(p / p0 - 1 - result["gain"]) / abs(p / p0 - 1 or 1),
                                  abs(p - result["farm_power"]) / p)
            row = {"layout": layout, "ws": ws, "wd": wd, "rotor": ra, "ga_gain": ga["gain"],
                   "ga_seconds": ga["seconds"], "ga_evals_per_s": ga["evaluations"] / ga["seconds"],
                   "pywake_batched_evals_per_s": py_rate}
            for o, r in fast.items():
                row[f"{o}_gain"] = r["gain"]
                row[f"{o}_seconds"] = r["seconds"]
                row[f"{o}_of_ga"] = (r["farm_power"] - r["baseline_farm_power"]) / \
                    (ga["farm_power"] - ga["baseline_farm_power"]) if ga["gain"] > 0 else float("nan")
            rows.append(row)
            print(json.dumps(row), flush=True)
    x, y = read_layout("hornsrev1.yaml")
    flor = {wd: floris_sr(x, y, 8.0, wd) for wd in (270, 222)}
    print()
    print(f"{'case':<22} {'rotor':<6} {'GA gain':>8} {'GA s':>6} {'GA ev/s':>9} {'PyWake ev/s':>11} "
          f"{'anytime':>8} {'% of GA':>8} {'SR[5,4]':>8} {'% of GA':>8} {'geom':>7}")
    for r in rows:
        print(f"{r['layout'][:-5] + ' ' + str(r['ws']) + '/' + str(r['wd']):<22} {r['rotor']:<6} "
              f"{100 * r['ga_gain']:>7.2f}% {r['ga_seconds']:>6.2f} {r['ga_evals_per_s']:>9.0f} "
              f"{r['pywake_batched_evals_per_s']:>11.0f} {100 * r['anytime_gain']:>7.2f}% "
              f"{100 * r['anytime_of_ga']:>7.1f}% {100 * r['serial-refine_gain']:>7.2f}% "
              f"{100 * r['serial-refine_of_ga']:>7.1f}% {100 * r['geometric_gain']:>6.2f}%")
    for wd, f in flor.items():
        print(f"FLORIS 4.7 Serial-Refine [5,4], Horns Rev 1 8/{wd}, own model (gauss/jimenez/sosfs, "
              f"rotor centre): gain {100 * f['gain']:+.2f} %, {f['seconds_cpu']:.1f} s CPU")
    print(f"PyWake re-evaluation of every returned yaw: worst relative disagreement {worst_check:.1e}")
    if worst_check > 1e-6:
        sys.exit("PyWake does not confirm the reported gains")


if __name__ == "__main__":
    main()
