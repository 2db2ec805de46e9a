"""Horns Rev 1 scaled to other spacings: the surrogate's direction sweep against the wake model.

Usage: .venv/bin/python scripts/hr1_spacing_sweep.py [--model DIR] [--wakesteer BIN]

Horns Rev 1 (7 D) is scaled about its centre to 4, 5, 6, 7, 8 and 9 D and swept at 10 m/s,
TI 0.05, zero yaw, every 3°, with niayifar and gq4x4 (the evaluation's sweep conditions).
Both backends of `wakesteer farm-power` score the same cases; per spacing this prints the
sweep's mean and minimum accuracy, 1 - |P̂ - P| / P, and the surrogate's error at 270°.
"""
import argparse
import json
import pathlib
import subprocess
import tempfile

import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
SPACINGS_D = [4, 5, 6, 7, 8, 9]
HR1_SPACING_D = 7
DIRECTIONS = range(0, 360, 3)

parser = argparse.ArgumentParser()
parser.add_argument("--model", help="surrogate model directory (default: the shipped one)")
parser.add_argument("--wakesteer", default=str(ROOT / "target/release/wakesteer"))
args = parser.parse_args()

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

with tempfile.TemporaryDirectory() as tmp:
    path = pathlib.Path(tmp) / "cases.json"
    path.write_text(json.dumps({"format": "wakesteer-cases", "meta": {}, "n_cases": len(cases),
                                "cases": cases}))

    def farm_power(backend):
        cmd = [args.wakesteer, "farm-power", "--cases", str(path), "--backend", backend]
        if backend == "surrogate" and args.model:
            cmd += ["--model", args.model]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        return [c["farm_power"] for c in json.loads(out)["cases"]]

    truth, predicted = farm_power("wake"), farm_power("surrogate")

for spacing in SPACINGS_D:
    rows = [(c["wd"], p / t - 1) for c, t, p in zip(cases, truth, predicted)
            if c["group"] == f"{spacing}D"]
    accuracy = [1 - abs(e) for _, e in rows]
    at_270 = dict(rows)[270.0]
    print(f"{spacing} D: sweep mean {100 * sum(accuracy) / len(accuracy):.2f} %, "
          f"min {100 * min(accuracy):.2f} %, error at 270° {100 * at_270:+.1f} %")
