"""Where the surrogate's yaw quality goes: each backend's GA optima scored by both backends.

Usage: .venv/bin/python scripts/diagnostics/yaw_gap.py [--model DIR] [--wakesteer BIN]
           [--layout FILE] [--ws 8 --wd 270 --ti 0.06] [--seeds 1 2 3]
           [--population 100 --generations 50]

The defaults are `wakesteer evaluate`'s yaw-quality run on Horns Rev 1 (niayifar, gq4x4).
For each seed, `wakesteer optimise --optimiser ga` runs once on the wake model and once on the
surrogate; `wakesteer farm-power` then scores every resulting yaw, and zero yaw, on both
backends. The surrogate's error at the wake GA's optima (where it may be pessimistic) and at
its own (where a GA finds what it overrates) tells a model error from a search that fell
short: the GA on the surrogate can only choose the wake GA's yaw if the surrogate rates it
higher.
"""
import argparse
import json
import pathlib
import subprocess

import yaml

from farm_power import farm_power, model_args

ROOT = pathlib.Path(__file__).resolve().parents[2]

parser = argparse.ArgumentParser()
parser.add_argument("--model", help="surrogate model directory (default: the shipped one)")
parser.add_argument("--wakesteer", default=str(ROOT / "target/release/wakesteer"))
parser.add_argument("--layout", default=str(ROOT / "config/layouts/hornsrev1.yaml"))
parser.add_argument("--ws", type=float, default=8.0)
parser.add_argument("--wd", type=float, default=270.0)
parser.add_argument("--ti", type=float, default=0.06)
parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
parser.add_argument("--population", type=int, default=100)
parser.add_argument("--generations", type=int, default=50)
args = parser.parse_args()
BACKENDS = ["wake", "surrogate"]
# The wake model's settings for both `optimise` and `farm-power`: the shipped surrogate's
# training data was made with them.
VARIANT, ROTOR_AVERAGE = "niayifar", "gq4x4"


def optimise(backend, seed):
    cmd = [args.wakesteer, "optimise", "--backend", backend,
           "--layout", str(pathlib.Path(args.layout).resolve()), "--ws", str(args.ws),
           "--wd", str(args.wd), "--ti", str(args.ti), "--variant", VARIANT,
           "--rotor-average", ROTOR_AVERAGE, "--optimiser", "ga",
           "--population", str(args.population), "--generations", str(args.generations),
           "--seed", str(seed), "--json", *model_args(backend, args.model)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout
    return json.loads(out)["yaw"]


layout = yaml.safe_load(pathlib.Path(args.layout).read_text())
x = [t["x"] for t in layout["turbines"]]
y = [t["y"] for t in layout["turbines"]]
yaws = {("zero", 0): [0.0] * len(x)}
for seed in args.seeds:
    for backend in BACKENDS:
        yaws[(backend, seed)] = optimise(backend, seed)

runs = list(yaws)
cases = [{"id": f"{run}_{seed}", "group": run, "variant": VARIANT, "rotor_average": ROTOR_AVERAGE,
          "ws": args.ws, "wd": args.wd, "ti": args.ti, "x": x, "y": y, "yaw": yaws[(run, seed)]}
         for run, seed in runs]


def scored(backend):
    """Farm power by run, as `backend` scores it."""
    out = farm_power(args.wakesteer, cases, backend, args.model)
    return {run: c["farm_power"] for run, c in zip(runs, out)}


truth, predicted = scored("wake"), scored("surrogate")
print(f"{'GA on':10s} {'seed':>4s} {'wake model':>11s} {'surrogate':>10s} {'error':>7s}")
for run, seed in runs:
    t, p = truth[(run, seed)], predicted[(run, seed)]
    print(f"{run:10s} {seed:>4d} {t / 1e6:8.3f} MW {p / 1e6:7.3f} MW {100 * (p / t - 1):+6.2f} %")
zero = truth[("zero", 0)]
for seed in args.seeds:
    w, s = truth[("wake", seed)], truth[("surrogate", seed)]
    rated_higher = predicted[("wake", seed)] > predicted[("surrogate", seed)]
    print(f"seed {seed}: yaw quality {100 * s / w:.2f} %, gain captured "
          f"{100 * (s - zero) / (w - zero):.1f} %; the surrogate rates the wake GA's yaw "
          f"{'higher' if rated_higher else 'lower'} than its own")
