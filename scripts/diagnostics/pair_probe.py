"""Turbines in a row: the surrogate's error deep in a wake, by wind speed, TI and spacing.

Usage: .venv/bin/python scripts/diagnostics/pair_probe.py [--grid] [--wakesteer BIN] [MODEL_DIR ...]

The simplest wake there is, one V80 straight behind another at 5, 7 and 9 D, unyawed, at
8, 10 and 12 m/s and TI 0.05-0.10, with niayifar and gq4x4. Both backends of `wakesteer
farm-power` score the same cases; each row prints the surrogate's relative error in the
second turbine's power, one column per model (no model: the shipped one). A model whose
error moves with TI at a fixed ws and spacing has learned the wake's TI dependence poorly.

--grid puts a regular 8 x 10 grid (Horns Rev 1's size, 10 turbines a row) in the same wind
along its rows, and prints the error in farm power: the same question ten wakes deep.
"""
import argparse
import pathlib

from farm_power import farm_power

ROOT = pathlib.Path(__file__).resolve().parents[2]
DIAMETER_M = 80.0
GRID_ROWS, GRID_COLUMNS = 8, 10

parser = argparse.ArgumentParser()
parser.add_argument("models", nargs="*", help="surrogate model directories")
parser.add_argument("--grid", action="store_true", help="8 x 10 grids instead of pairs")
parser.add_argument("--wakesteer", default=str(ROOT / "target/release/wakesteer"))
args = parser.parse_args()
models = args.models or [None]


def layout(spacing):
    """Rows across the wind (y), turbines along it (x), `spacing` D apart."""
    rows, columns = (GRID_ROWS, GRID_COLUMNS) if args.grid else (1, 2)
    step = spacing * DIAMETER_M
    return ([c * step for r in range(rows) for c in range(columns)],
            [r * step for r in range(rows) for c in range(columns)])


cases = []
for ws in (8.0, 10.0, 12.0):
    for ti in (0.05, 0.055, 0.06, 0.07, 0.08, 0.1):
        for spacing in (5, 7, 9):
            x, y = layout(spacing)
            cases.append({"id": f"{ws:4.1f} m/s  TI {ti:.3f}  {spacing} D", "variant": "niayifar",
                          "rotor_average": "gq4x4", "ws": ws, "wd": 270.0, "ti": ti,
                          "x": x, "y": y, "yaw": [0.0] * len(x)})


def measured(case):
    """What the rows compare: the farm's power, or the second turbine's."""
    return case["farm_power"] if args.grid else case["power"][1]


truth = farm_power(args.wakesteer, cases, "wake")
predicted = [farm_power(args.wakesteer, cases, "surrogate", m) for m in models]
what = "farm power" if args.grid else "second turbine's"
print(f"{what} error [%]:", "  ".join(m or "shipped" for m in models))
for k, case in enumerate(cases):
    errors = (100 * (measured(p[k]) / measured(truth[k]) - 1) for p in predicted)
    print(f"{case['id']}  " + "  ".join(f"{e:+5.1f}" for e in errors))
