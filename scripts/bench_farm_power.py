"""`wakesteer farm-power` on a file of Horns Rev 1 cases against PyWake 2.6.20's batched
(time-series) mode, in one run: the marginal wall time per case of each.

    scripts/bench_farm_power.py [--cases 5000] [--rotor-average centre|gq4x4] [--repeats 3]

Every case is Horns Rev 1 at 8 m/s from 270°, TI 0.06, niayifar, with its own random yaw
(seeded). wakesteer reads them as a case file (`--cases`: positions and every output per
case, JSON) and as a CSV table on the layout (`--series`: the farm power per row, and with
`--per-turbine` each turbine's power, effective speed and ct too).
Its marginal cost is the slope between a file of a fifth of the cases and
the whole file (what a case adds once the process, the turbine and the parse are paid for);
PyWake's is one time-series call on all the cases divided by their number. Both are the
median of --repeats runs, wall time on every core. It checks that both give the same farm
powers. It needs a release build (`cargo build --release`).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from py_wake.deficit_models import NiayifarGaussianDeficit
from py_wake.deflection_models import JimenezWakeDeflection
from py_wake.examples.data.hornsrev1 import V80, wt_x, wt_y
from py_wake.rotor_avg_models import GQGridRotorAvg
from py_wake.site import UniformSite
from py_wake.superposition_models import SquaredSum
from py_wake.wind_farm_models import PropagateDownwind

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "wakesteer")
WS, WD, TI = 8.0, 270.0, 0.06


def case_file(path, yaw, rotor_average):
    cases = [{"id": f"c{i}", "variant": "niayifar", "ws": WS, "wd": WD, "ti": TI,
              "rotor_average": rotor_average, "x": list(map(float, wt_x)), "y": list(map(float, wt_y)),
              "yaw": list(map(float, row))} for i, row in enumerate(yaw)]
    with open(path, "w") as f:
        json.dump({"cases": cases}, f)


def series_file(path, yaw):
    ids = [f"WT{i + 1:02d}" for i in range(yaw.shape[1])]
    with open(path, "w") as f:
        f.write(",".join(["ws", "wd", "ti"] + ids) + "\n")
        for row in yaw:
            f.write(",".join(map(repr, [WS, WD, TI] + list(map(float, row)))) + "\n")


def median_seconds(fn, repeats):
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return float(np.median(samples))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=5000)
    parser.add_argument("--rotor-average", choices=["centre", "gq4x4"], default="centre")
    parser.add_argument("--repeats", type=int, default=3)
    options = parser.parse_args()
    n, small = options.cases, options.cases // 5
    yaw = np.random.default_rng(1).uniform(-30, 30, size=(n, len(wt_x)))
    layout = os.path.join(ROOT, "config", "layouts", "hornsrev1.yaml")
    series = lambda path, rows, rotor: series_file(path, rows)
    series_flags = lambda path: ["--series", path, "--layout", layout,
                                 "--rotor-average", options.rotor_average]
    formats = {
        "cases": (case_file, lambda path: ["--cases", path], ".json"),
        "series": (series, series_flags, ".csv"),
        "series --per-turbine": (series, lambda path: series_flags(path) + ["--per-turbine"], ".csv"),
    }
    marginal, ours = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (write, flags, ext) in formats.items():
            paths = {}
            for count in (small, n):
                paths[count] = os.path.join(tmp, f"{name.split()[0]}_{count}{ext}")
                write(paths[count], yaw[:count], options.rotor_average)
            out = os.path.join(tmp, "out" + ext)
            run = lambda count: subprocess.run([BIN, "farm-power", *flags(paths[count]), "-o", out],
                                               check=True, capture_output=True)
            seconds = {count: median_seconds(lambda: run(count), options.repeats)
                       for count in (small, n)}
            marginal[name] = ((seconds[n] - seconds[small]) / (n - small), seconds)
            run(n)
            if ext == ".json":
                ours[name] = np.array([c["farm_power"] for c in json.load(open(out))["cases"]])
            else:
                ours[name] = np.loadtxt(out, delimiter=",", skiprows=1, usecols=3)

    kw = {"rotorAvgModel": GQGridRotorAvg(4, 4)} if options.rotor_average == "gq4x4" else {}
    wfm = PropagateDownwind(UniformSite(p_wd=[1], ti=TI), V80(),
                            wake_deficitModel=NiayifarGaussianDeficit(use_effective_ti=False, **kw),
                            superpositionModel=SquaredSum(), deflectionModel=JimenezWakeDeflection())
    pywake = lambda: wfm(wt_x, wt_y, wd=np.full(n, WD), ws=np.full(n, WS), TI=np.full(n, TI),
                         yaw=yaw.T, tilt=0, time=True)
    result = pywake()
    pywake_s = median_seconds(pywake, options.repeats)
    pywake_per_case = pywake_s / n
    theirs = result.Power.values.sum(axis=0)
    rel = max(float(np.max(np.abs(v - theirs) / theirs)) for v in ours.values())

    print(f"Horns Rev 1, {n} cases ({options.rotor_average}, random yaw), wall time, median of {options.repeats}:")
    for name, (per_case, seconds) in marginal.items():
        print(f"  wakesteer farm-power --{name}: {small} cases {seconds[small]:.3f} s, {n} cases "
              f"{seconds[n]:.3f} s; marginal {per_case * 1e6:.1f} us per case, "
              f"{pywake_per_case / per_case:.0f}x PyWake")
    print(f"  PyWake time series:   {n} cases {pywake_s:.3f} s; {pywake_per_case * 1e6:.1f} us per case")
    print(f"  largest relative farm-power difference {rel:.1e}")
    if rel > 1e-7:
        sys.exit(f"wakesteer and PyWake disagree: {rel:.2e}")


if __name__ == "__main__":
    main()
