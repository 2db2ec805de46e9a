"""The surrogates beside the wake simulator, in one run, on Horns Rev 1 at 8 m/s from 270°:

1. evaluations/s on one GA generation of 200 random yaw vectors (criterion,
   `cargo bench --bench wake`): the wake simulator at the rotor centre and gq4x4, the shipped
   residual surrogate, the residual preset with every upstream pair (residual-dense), and the
   graph transformer that was shipped before it (models/wakesteer-cpu);
2. the GA 200 × 500 (`wakesteer optimise --json`) on each backend, its yaw re-scored by the
   wake simulator (niayifar, gq4x4): wall time and the gain it really gives. The graph
   transformer runs 200 × 5 only (at ~25 evaluations/s the full GA takes over an hour): its
   time for 500 generations is projected from that, and says so.

    scripts/bench_surrogate.py [--skip-criterion]

It needs a release build (`cargo build --release`)."""
import argparse
import json
import os
import subprocess
import sys

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "wakesteer")
WIND = ["--ws", "8", "--wd", "270", "--ti", "0.06"]
GRAPH = os.path.join(ROOT, "models", "wakesteer-cpu")

# criterion group/function → the row it fills.
RATES = [
    ("hornsrev1_centre/batch_200", "wake simulator, rotor centre"),
    ("hornsrev1_gq4x4/batch_200", "wake simulator, gq4x4"),
    ("hornsrev1_surrogate_batch_200/shipped", "residual surrogate (shipped)"),
    ("hornsrev1_surrogate_batch_200/residual-dense", "residual, every upstream pair"),
    ("hornsrev1_surrogate_batch_200/wakesteer-cpu", "graph transformer (wakesteer-cpu)"),
]


def criterion_rates(run: bool) -> dict:
    if run:
        pattern = "|".join(name + "$" for name, _ in RATES)
        subprocess.run(["cargo", "bench", "--bench", "wake", "--", pattern], cwd=ROOT, check=True,
                       stdout=subprocess.DEVNULL)
    rates = {}
    for name, _ in RATES:
        path = os.path.join(ROOT, "target", "criterion", *name.split("/"), "new", "estimates.json")
        with open(path) as f:
            nanoseconds = json.load(f)["mean"]["point_estimate"]
        rates[name] = 200 / (nanoseconds * 1e-9)
    return rates


def optimise(args: list) -> dict:
    out = subprocess.run([BIN, "optimise", *WIND, "--optimiser", "ga", "--population", "200",
                          "--seed", "1", "--json", *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def hornsrev1() -> tuple:
    with open(os.path.join(ROOT, "config", "layouts", "hornsrev1.yaml")) as f:
        turbines = yaml.safe_load(f)["turbines"]
    return [t["x"] for t in turbines], [t["y"] for t in turbines]


def rescored(yaw: list) -> float:
    """Farm power [W] of Horns Rev 1 at `yaw` by the wake simulator (niayifar, gq4x4)."""
    x, y = hornsrev1()
    query = {"cases": [{"id": "rescore", "variant": "niayifar", "rotor_average": "gq4x4",
                        "ws": 8.0, "wd": 270.0, "ti": 0.06, "x": x, "y": y, "yaw": yaw}]}
    out = subprocess.run([BIN, "farm-power", "--cases", "-"], input=json.dumps(query), check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout)["cases"][0]["farm_power"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-criterion", action="store_true",
                        help="read the last criterion results instead of running them")
    options = parser.parse_args()
    rates = criterion_rates(not options.skip_criterion)
    print("One GA generation of 200 on Horns Rev 1 (criterion):\n")
    print("| model | evaluations/s | the wake simulator (gq4x4) is faster by |")
    print("|---|---|---|")
    gq = rates["hornsrev1_gq4x4/batch_200"]
    for name, label in RATES:
        print(f"| {label} | {rates[name]:,.0f} | {gq / rates[name]:.3g}× |")

    runs = [
        ("wake simulator, rotor centre", ["--backend", "wake", "--rotor-average", "centre"], 500),
        ("wake simulator, gq4x4", ["--backend", "wake"], 500),
        ("residual surrogate (shipped)", ["--backend", "surrogate"], 500),
        ("graph transformer (wakesteer-cpu)", ["--backend", "surrogate", "--model", GRAPH], 5),
    ]
    print("\nGA 200 × 500, seed 1, yaw re-scored by the wake simulator (niayifar, gq4x4):\n")
    print("| backend | generations run | wall s | 200 × 500 s | gain re-scored | of the wake GA's |")
    print("|---|---|---|---|---|---|")
    results = []
    for label, args, generations in runs:
        r = optimise(args + ["--generations", str(generations)])
        power = rescored(r["yaw"])
        results.append((label, generations, r, power))
    baseline = rescored([0.0] * len(results[0][2]["yaw"]))
    wake_gain = results[1][3] / baseline - 1
    for label, generations, r, power in results:
        gain = power / baseline - 1
        full = r["seconds"] * 500 / generations
        projected = f"{full:.1f}" if generations == 500 else f"{full:.0f} (projected)"
        print(f"| {label} | {generations} | {r['seconds']:.1f} | {projected} | {100 * gain:.2f} % | "
              f"{100 * gain / wake_gain:.2f} % |")
    shipped = results[2]
    if shipped[2]["seconds"] > 60 or (shipped[3] / baseline - 1) < 0.995 * wake_gain:
        sys.exit("the shipped surrogate misses its target: GA 200 × 500 in 60 s at 99.5 % of the gain")


if __name__ == "__main__":
    main()
