"""Decision latency of the control core on Horns Rev 1 with the default optimiser and budget:
a release dry run on a veering wind (re-optimising at every decision), then the
compute_seconds of every recorded Decision. Prints p50, p99, the max and the fallbacks.

    scripts/bench_control.py [--objective wake_model|surrogate] [--model DIR] [--wd-std DEG|estimate|none]
                             [--table FILE]

The objective averages over the direction's uncertainty as config/controller.yaml sets it
unless --wd-std says otherwise (none: the deterministic objective). The targets: p99 under
1 s with the wake model, under 5 s with the surrogate (the shipped one unless --model names
another), under 1 ms looking offsets up in a yaw table (--table, from `wakesteer yaw-table`
within the controller's bounds; the objective then only predicts the decision's power)."""
import argparse
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


TARGETS = {"wake_model": 1.0, "surrogate": 5.0}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objective", choices=sorted(TARGETS), default="wake_model")
    parser.add_argument("--model", help="surrogate directory (with --objective surrogate)")
    parser.add_argument("--table", help="look offsets up in this yaw table instead of searching")
    parser.add_argument("--wd-std", help="optimise the expected power over this direction σ "
                        "(degrees, estimate, or none for the deterministic objective)")
    options = parser.parse_args()
    objective = f"objective: {{kind: {options.objective}"
    if options.model:
        objective += f", model: {os.path.abspath(options.model)}"
    if options.wd_std == "none":
        objective += ", uncertainty: null"
    elif options.wd_std == "estimate":
        objective += ", uncertainty: {wd_std: estimate}"
    elif options.wd_std:
        objective += f", uncertainty: {{wd_std: {float(options.wd_std)}, sensor_std: 0.0}}"
    objective += "}\n"
    with tempfile.TemporaryDirectory() as tmp:
        wind = os.path.join(tmp, "wind.csv")
        with open(wind, "w") as f:
            f.write("t,speed,direction,ti\n")
            for k in range(1800):  # 30 min at 1 Hz, veering 250 -> 290 deg
                f.write(f"{k},{8 + math.sin(k / 120):.3f},{250 + 40 * k / 1800:.3f},0.06\n")
        config = os.path.join(tmp, "controller.yaml")
        optimiser = f", optimiser: {{kind: table, path: {os.path.abspath(options.table)}}}" if options.table else ""
        with open(config, "w") as f:
            f.write(f"layout: {ROOT}/config/layouts/hornsrev1.yaml\n"
                    f"control: {{reoptimise_direction: 0.0, min_dwell: 0.0, filter_seconds: 10.0{optimiser}}}\n"
                    + objective)
        subprocess.run([os.path.join(ROOT, "target", "release", "wakesteer"), "dry-run", "--config", config,
                        "--wind", wind, "-o", tmp], check=True, capture_output=True)
        seconds, evaluations, fallbacks = [], [], 0
        with open(os.path.join(tmp, "dry_run_000.mcap"), "rb") as f:
            for _, channel, _, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                if channel.topic != "/wakesteer/decision":
                    continue
                if d.fallback:
                    fallbacks += 1
                else:
                    seconds.append(d.compute_seconds)
                    evaluations.append(d.evaluations)
    s = np.array(seconds)
    target = 1e-3 if options.table else TARGETS[options.objective]
    uncertainty = f", wd σ {options.wd_std}" if options.wd_std else ", wd σ as configured"
    show = (lambda t: f"{1e3 * t:.3f} ms") if options.table else (lambda t: f"{t:.3f} s")
    steering = f"table {options.table}" if options.table else "anytime, default budget"
    print(f"Horns Rev 1, {options.objective} (niayifar, gq4x4){uncertainty}, {steering}: "
          f"{len(s)} decisions, latency p50 {show(np.percentile(s, 50))}, p99 {show(np.percentile(s, 99))}, "
          f"max {show(s.max())}; evaluations per decision median {int(np.median(evaluations))}; "
          f"{fallbacks} fallbacks")
    if np.percentile(s, 99) > target:
        sys.exit(f"p99 decision latency above the {target:g} s target")


if __name__ == "__main__":
    main()
