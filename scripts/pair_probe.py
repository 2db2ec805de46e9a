"""Two turbines in a row: the surrogate's error on the second, by wind speed, TI and spacing.

Usage: .venv/bin/python scripts/pair_probe.py [--wakesteer BIN] [MODEL_DIR ...]

The simplest wake there is, one V80 straight behind another at 5, 7 and 9 D, unyawed, at
8, 10 and 12 m/s and TI 0.05-0.10, with niayifar and gq4x4. Both backends of `wakesteer
farm-power` score the same cases; each row prints the surrogate's relative error in the
second turbine's power, one column per model (no model: the shipped one). A model whose
error moves with TI at a fixed ws and spacing has learned the wake's TI dependence poorly.
"""
import argparse
import pathlib

from farm_power import farm_power

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIAMETER_M = 80.0

parser = argparse.ArgumentParser()
parser.add_argument("models", nargs="*", help="surrogate model directories")
parser.add_argument("--wakesteer", default=str(ROOT / "target/release/wakesteer"))
args = parser.parse_args()
models = args.models or [None]

cases = [
    {"id": f"{ws:4.1f} m/s  TI {ti:.3f}  {spacing} D", "variant": "niayifar",
     "rotor_average": "gq4x4", "ws": ws, "wd": 270.0, "ti": ti,
     "x": [0.0, spacing * DIAMETER_M], "y": [0.0, 0.0], "yaw": [0.0, 0.0]}
    for ws in (8.0, 10.0, 12.0)
    for ti in (0.05, 0.055, 0.06, 0.07, 0.08, 0.1)
    for spacing in (5, 7, 9)
]
truth = farm_power(args.wakesteer, cases, "wake")
predicted = [farm_power(args.wakesteer, cases, "surrogate", m) for m in models]
print("second turbine's error [%]:", "  ".join(m or "shipped" for m in models))
for k, case in enumerate(cases):
    errors = (100 * (p[k]["power"][1] / truth[k]["power"][1] - 1) for p in predicted)
    print(f"{case['id']}  " + "  ".join(f"{e:+5.1f}" for e in errors))
