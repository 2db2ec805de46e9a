"""Horns Rev 1's yaw table and what it is worth, in one run: the full table (every degree,
4-12 m/s at 1 m/s, one TI: 3,240 bins) and its wall time; on 20 random bins (seeded) the
table's gain beside the GA 200 x 500's at that bin (`wakesteer optimise --optimiser ga`);
then the AEP on Horns Rev 1's wind rose with and without the table, per sector.

    scripts/bench_table.py [--ti 0.1] [--evaluations 2000] [--bins 20] [--keep DIR]

It needs a release build (`cargo build --release`)."""
import argparse
import json
import os
import random
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "wakesteer")


def run(*args):
    return subprocess.run([BIN, *args], capture_output=True, text=True, check=True).stdout


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ti", type=float, default=0.1, help="the site's TI (Hornsrev1Site: 0.1)")
    parser.add_argument("--evaluations", type=int, default=2000, help="per bin")
    parser.add_argument("--bins", type=int, default=20, help="random bins checked against the GA")
    parser.add_argument("--keep", help="write the table here instead of a temporary folder")
    options = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(options.keep or tmp, "hornsrev1_table.json")
        started = time.perf_counter()
        run("yaw-table", "--ti", str(options.ti), "--evaluations", str(options.evaluations), "-o", out)
        seconds = time.perf_counter() - started
        table = json.load(open(out))
        print(f"Horns Rev 1 yaw table: {len(table['bins'])} bins, {options.evaluations} evaluations "
              f"each, TI {options.ti}: {seconds:.0f} s\n")

        rng = random.Random(1)
        print("| bin | table gain | GA 200 × 500 gain | table / GA |\n|---|---|---|---|")
        worst = None
        for b in rng.sample(table["bins"], options.bins):
            ga = json.loads(run("optimise", "--ws", str(b["ws"]), "--wd", str(b["wd"]), "--ti", str(options.ti),
                                "--optimiser", "ga", "--population", "200", "--generations", "500", "--json"))
            # Where neither finds a gain worth a watt's share, the ratio means nothing.
            ratio = b["gain"] / ga["gain"] if ga["gain"] > 1e-5 else None
            if ratio is not None:
                worst = ratio if worst is None else min(worst, ratio)
            shown = f"{100 * ratio:.2f} %" if ratio is not None else "no gain to find"
            print(f"| {b['wd']:.0f}° {b['ws']:.0f} m/s | {100 * b['gain']:+.3f} % | {100 * ga['gain']:+.3f} % "
                  f"| {shown} |")
        if worst is not None:
            print(f"\nworst table / GA: {100 * worst:.2f} %")

        aep = json.loads(run("aep", "--yaw-table", out, "--json"))
        print("\nAEP on Hornsrev1Site (every degree, 3-25 m/s; the table steers 4-12 m/s):\n")
        print("| sector | AEP GWh | steered GWh | uplift |\n|---|---|---|---|")
        for s in aep["sectors"]:
            print(f"| {s['direction']:.0f}° | {s['aep_gwh']:.3f} | {s['aep_steered_gwh']:.3f} | "
                  f"{s['uplift_pct']:+.3f} % |")
        print(f"| total | {aep['aep_gwh']:.3f} | {aep['aep_steered_gwh']:.3f} | {aep['uplift_pct']:+.3f} % |")


if __name__ == "__main__":
    main()
