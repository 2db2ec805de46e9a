"""Horns Rev 1's AEP on its wind rose, wakesteer beside PyWake 2.6.20 in one run: PyWake's
defaults (every degree, 3-25 m/s: 8,280 flow cases), niayifar with GQGridRotorAvg(4, 4),
Jiménez deflection, squared sum, on Hornsrev1Site (config/sites/hornsrev1.yaml). Prints
both AEPs (with and without wakes), their relative difference and both wall times (the
median of --repeat runs each, alternating; wakesteer's includes starting the process).
With --turbulence, both add Crespo-Hernández's turbulence (PyWake's CrespoHernandez() and
Niayifar's expansion from the effective TI).

    scripts/bench_aep.py [--wd-step DEG] [--repeat 3] [--turbulence]

It needs a release build (`cargo build --release`)."""
import argparse
import json
import os
import subprocess
import time

import numpy as np
import yaml
from py_wake.deficit_models import NiayifarGaussianDeficit
from py_wake.deflection_models import JimenezWakeDeflection
from py_wake.examples.data.hornsrev1 import V80, Hornsrev1Site
from py_wake.rotor_avg_models import GQGridRotorAvg
from py_wake.superposition_models import SquaredSum
from py_wake.turbulence_models import CrespoHernandez
from py_wake.wind_farm_models import PropagateDownwind

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "wakesteer")
LAYOUT = os.path.join(ROOT, "config", "layouts", "hornsrev1.yaml")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wd-step", type=float, default=1.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--turbulence", action="store_true")
    options = parser.parse_args()

    turbines = yaml.safe_load(open(LAYOUT))["turbines"]
    x, y = [t["x"] for t in turbines], [t["y"] for t in turbines]
    wfm = PropagateDownwind(Hornsrev1Site(), V80(),
                            wake_deficitModel=NiayifarGaussianDeficit(use_effective_ti=options.turbulence,
                                                                      rotorAvgModel=GQGridRotorAvg(4, 4)),
                            superpositionModel=SquaredSum(), deflectionModel=JimenezWakeDeflection(),
                            turbulenceModel=CrespoHernandez() if options.turbulence else None)
    turbulence = ["--turbulence", "crespo-hernandez"] if options.turbulence else []
    ours_times, pywake_times = [], []
    for _ in range(options.repeat):
        started = time.perf_counter()
        out = subprocess.run([BIN, "aep", "--layout", LAYOUT, "--wd-step", str(options.wd_step), "--json",
                              *turbulence],
                             capture_output=True, text=True, check=True)
        ours_times.append(time.perf_counter() - started)
        ours = json.loads(out.stdout)
        started = time.perf_counter()
        sim = wfm(x, y, wd=np.arange(0, 360, options.wd_step), ws=np.arange(3, 26), yaw=0, tilt=0)
        theirs = {"aep_gwh": float(sim.aep().sum()),
                  "aep_no_wake_gwh": float(sim.aep(with_wake_loss=False).sum())}
        pywake_times.append(time.perf_counter() - started)
    ours_s, pywake_s = float(np.median(ours_times)), float(np.median(pywake_times))

    print(f"Horns Rev 1 on Hornsrev1Site, {ours['flow_cases']} flow cases (wd step {options.wd_step:g}°, "
          f"3-25 m/s), niayifar gq4x4{', Crespo-Hernández' if options.turbulence else ''}:\n")
    print("| | wakesteer | PyWake 2.6.20 | relative difference |\n|---|---|---|---|")
    for key, label in [("aep_gwh", "AEP, GWh"), ("aep_no_wake_gwh", "AEP without wakes, GWh")]:
        print(f"| {label} | {ours[key]:.6f} | {theirs[key]:.6f} | {abs(ours[key] / theirs[key] - 1):.1e} |")
    print(f"| wall time, s | {ours_s:.2f} | {pywake_s:.1f} | PyWake / wakesteer: {pywake_s / ours_s:.0f}× |")


if __name__ == "__main__":
    main()
