"""Horns Rev 1 scaled to other spacings: the surrogate's direction sweep against the wake model.

Usage: .venv/bin/python scripts/diagnostics/hr1_spacing_sweep.py [--model DIR | --rotor-centre]
                                                    [--wakesteer BIN] [--detail]

Horns Rev 1 (7 D) is scaled about its centre to 4, 5, 6, 7, 8 and 9 D and swept at 10 m/s,
TI 0.05, zero yaw, every 3°, with niayifar and gq4x4 (the evaluation's sweep conditions).
Both backends of `wakesteer farm-power` score the same cases; per spacing this prints the
sweep's mean and minimum accuracy, 1 - |P̂ - P| / P, the direction of the minimum, and the
surrogate's error at 270°.

--detail sweeps the farm as built (7 D) every 1°, as `wakesteer evaluate` does, and adds the
surrogate's error in each of the wake model's dips (its deepest local minima of farm power),
the error's range outside them, and at 270° the error of each column (the wind meets column
1 first; PyWake's order is column by column, 8 turbines each).

--rotor-centre scores the wake model at the rotor centre in place of the surrogate: the
physics the surrogate's wake prior starts from (docs/wake-model.md §7), as a baseline.
"""
import argparse
import pathlib

import yaml

from farm_power import farm_power

ROOT = pathlib.Path(__file__).resolve().parents[2]
HR1_SPACING_D = 7
HR1_ROWS = 8
DIP_HALF_WIDTH_DEG = 10
DIPS = 8

parser = argparse.ArgumentParser()
predictor = parser.add_mutually_exclusive_group()
predictor.add_argument("--model", help="surrogate model directory (default: the shipped one)")
predictor.add_argument("--rotor-centre", action="store_true",
                       help="score the wake model at the rotor centre instead of a surrogate")
parser.add_argument("--wakesteer", default=str(ROOT / "target/release/wakesteer"))
parser.add_argument("--detail", action="store_true", help="the farm as built, every 1°")
args = parser.parse_args()
SPACINGS_D = [HR1_SPACING_D] if args.detail else [4, 5, 6, 7, 8, 9]
DIRECTIONS = range(0, 360, 1 if args.detail else 3)

layout = yaml.safe_load((ROOT / "config/layouts/hornsrev1.yaml").read_text())
x0 = [t["x"] for t in layout["turbines"]]
y0 = [t["y"] for t in layout["turbines"]]
cx, cy = sum(x0) / len(x0), sum(y0) / len(y0)
cases = []
for spacing in SPACINGS_D:
    s = spacing / HR1_SPACING_D
    for wd in DIRECTIONS:
        cases.append({
            "id": f"{spacing}D_{wd}", "group": f"{spacing}D", "variant": "niayifar",
            "rotor_average": "gq4x4", "ws": 10.0, "wd": float(wd), "ti": 0.05,
            "x": [cx + s * (x - cx) for x in x0], "y": [cy + s * (y - cy) for y in y0],
            "yaw": [0.0] * len(x0),
        })

truth_cases = farm_power(args.wakesteer, cases, "wake")
if args.rotor_centre:
    name = "rotor-centre"
    predicted_cases = farm_power(args.wakesteer, [{**c, "rotor_average": "centre"} for c in cases],
                                 "wake")
else:
    name = "surrogate"
    predicted_cases = farm_power(args.wakesteer, cases, "surrogate", args.model)
truth = [c["farm_power"] for c in truth_cases]
predicted = [c["farm_power"] for c in predicted_cases]

for spacing in SPACINGS_D:
    rows = [(c["wd"], p / t - 1) for c, t, p in zip(cases, truth, predicted)
            if c["group"] == f"{spacing}D"]
    accuracy = [1 - abs(e) for _, e in rows]
    at_270 = dict(rows)[270.0]
    worst_wd, worst_error = max(rows, key=lambda row: abs(row[1]))  # the minimum accuracy
    print(f"{spacing} D: sweep mean {100 * sum(accuracy) / len(accuracy):.2f} %, "
          f"min {100 * (1 - abs(worst_error)):.2f} % (at {worst_wd:.0f}°, "
          f"error {100 * worst_error:+.1f} %), "
          f"error at 270° {100 * at_270:+.1f} %")

if args.detail:
    error = {c["wd"]: p / t - 1 for c, t, p in zip(cases, truth, predicted)}
    power = {c["wd"]: t for c, t in zip(cases, truth)}

    def around(wd):
        return [(wd + k) % 360 for k in range(-DIP_HALF_WIDTH_DEG, DIP_HALF_WIDTH_DEG + 1)]

    minima = [wd for wd in power if power[wd] == min(power[w] for w in around(wd))]
    dips = sorted(sorted(minima, key=lambda wd: power[wd])[:DIPS])
    print("dips (the wake model's deepest local minima of farm power):")
    for wd in dips:
        print(f"  {wd:5.0f}°: {power[wd] / 1e6:6.2f} MW, {name} error {100 * error[wd]:+.1f} %")
    near = {w for wd in dips for w in around(wd)}
    between = [e for wd, e in error.items() if wd not in near]
    print(f"more than {DIP_HALF_WIDTH_DEG}° from a dip: error {100 * min(between):+.1f} to "
          f"{100 * max(between):+.1f} %")
    case_270 = next(k for k, c in enumerate(cases) if c["wd"] == 270.0)
    t270, p270 = truth_cases[case_270]["power"], predicted_cases[case_270]["power"]
    columns = len(t270) // HR1_ROWS
    print("at 270°, by column (summed power):")
    for col in range(columns):
        turbines = range(col * HR1_ROWS, (col + 1) * HR1_ROWS)
        t, p = sum(t270[i] for i in turbines), sum(p270[i] for i in turbines)
        print(f"  column {col + 1:2d}: {t / 1e6:5.2f} MW, {name} error {100 * (p / t - 1):+.1f} %")
