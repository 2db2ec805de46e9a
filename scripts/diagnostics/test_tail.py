"""The tail of the test split: where the surrogate's farm-power accuracy is lowest, and
whether the wake model at the rotor centre (the physics its wake prior starts from) errs
there too.

Usage: .venv/bin/python scripts/diagnostics/test_tail.py DATA... [--model DIR] [--worst K]
                                             [--wakesteer BIN]

Reads the test split (split 2) of each dataset directory, scores every sample with
`wakesteer farm-power`, both with the surrogate and with the wake model at the rotor centre
(the dataset's variant), and compares them with the dataset's own farm power. Prints,
for each predictor, the mean and minimum of 1 - |P̂ - P| / P, the share of samples below
99 % and 97.5 %, and low quantiles; then the K worst samples of the surrogate with their
farm, wind, largest |yaw|, nearest-neighbour spacing and both predictors' errors.
"""
import argparse
import json
import pathlib

import numpy as np
from safetensors.numpy import load_file

from farm_power import farm_power

ROOT = pathlib.Path(__file__).resolve().parents[2]
TEST_SPLIT = 2
# The `style` codes of src/dataset.rs's part layout.
STYLES = ["cluster", "single-string", "multiple-string", "parallel-string", "grid"]
MIN_ACCURACY_TARGET = 0.975  # the minimum, as train.rs's MIN_ACCURACY_TARGET
QUANTILES = [1e-4, 1e-3, 1e-2]

parser = argparse.ArgumentParser()
parser.add_argument("data", nargs="+", help="dataset directories")
parser.add_argument("--model", help="surrogate model directory (default: the shipped one)")
parser.add_argument("--worst", type=int, default=15, help="how many worst samples to list")
parser.add_argument("--wakesteer", default=str(ROOT / "target/release/wakesteer"))
args = parser.parse_args()


def test_samples(directory):
    """The test split's samples of one dataset, as golden-schema cases plus their facts."""
    directory = pathlib.Path(directory)
    spec = json.loads((directory / "manifest.json").read_text())["spec"]
    diameter = spec["turbine"]["diameter"]
    samples = []
    for part in sorted(directory.glob("part-*.safetensors")):
        t = load_file(str(part))
        for s in np.flatnonzero(t["split"] == TEST_SPLIT):
            lo, hi = t["offsets"][s], t["offsets"][s + 1]
            xy = np.stack([t["x"][lo:hi], t["y"][lo:hi]], axis=1)
            gaps = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
            np.fill_diagonal(gaps, np.inf)
            samples.append({
                "data": directory.name, "scenario": int(t["scenario"][s]),
                "style": STYLES[t["style"][s]], "turbines": int(hi - lo),
                "spacing_d": float(gaps.min() / diameter) if hi - lo > 1 else float("nan"),
                "max_abs_yaw": float(np.abs(t["yaw"][lo:hi]).max()),
                "farm_power": float(t["farm_power"][s]),
                "case": {
                    "id": f"{directory.name}/{int(t['scenario'][s])}/{len(samples)}",
                    "variant": spec["variant"], "rotor_average": spec["rotor_average"],
                    "ws": float(t["ws"][s]), "wd": float(t["wd"][s]), "ti": float(t["ti"][s]),
                    "x": t["x"][lo:hi].tolist(), "y": t["y"][lo:hi].tolist(),
                    "yaw": t["yaw"][lo:hi].tolist(),
                },
            })
    return samples


def summary(name, errors):
    accuracy = 1 - np.abs(errors)
    below = accuracy < MIN_ACCURACY_TARGET
    quantiles = ", ".join(f"{100 * q:g} %: {100 * np.quantile(accuracy, q):.2f} %"
                          for q in QUANTILES)
    print(f"{name}: {len(accuracy)} samples, mean {100 * accuracy.mean():.2f} %, "
          f"min {100 * accuracy.min():.2f} %, below 99 %: {100 * (accuracy < 0.99).mean():.3f} %, "
          f"below {100 * MIN_ACCURACY_TARGET:g} %: {below.sum()} ({100 * below.mean():.3f} %); "
          f"quantiles {quantiles}")


samples = [s for d in args.data for s in test_samples(d)]
cases = [s["case"] for s in samples]
truth = np.array([s["farm_power"] for s in samples])
surrogate = np.array([c["farm_power"] for c in farm_power(args.wakesteer, cases, "surrogate",
                                                          args.model)])
centre = np.array([c["farm_power"] for c in farm_power(
    args.wakesteer, [{**c, "rotor_average": "centre"} for c in cases], "wake")])
surrogate_error, centre_error = surrogate / truth - 1, centre / truth - 1
summary("surrogate", surrogate_error)
summary("rotor centre", centre_error)
print(f"\n{'data':<16} {'scenario':>8} {'style':<16} {'n':>3} {'ws':>5} {'ti':>5} {'|yaw|':>5} "
      f"{'gap D':>5} {'surrogate':>9} {'centre':>7}")
for k in np.argsort(-np.abs(surrogate_error))[:args.worst]:
    s, c = samples[k], samples[k]["case"]
    print(f"{s['data']:<16} {s['scenario']:>8} {s['style']:<16} {s['turbines']:>3} "
          f"{c['ws']:>5.1f} {c['ti']:>5.3f} {s['max_abs_yaw']:>5.1f} {s['spacing_d']:>5.1f} "
          f"{100 * surrogate_error[k]:>+8.1f}% {100 * centre_error[k]:>+6.1f}%")
