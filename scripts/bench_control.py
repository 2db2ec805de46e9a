"""Decision latency of the control core on Horns Rev 1 with the wake-model objective and the
default optimiser and budget: a release dry run on a veering wind (re-optimising at every
decision), then the compute_seconds of every recorded Decision. Prints p50, p99 and the max."""
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    with tempfile.TemporaryDirectory() as tmp:
        wind = os.path.join(tmp, "wind.csv")
        with open(wind, "w") as f:
            f.write("t,speed,direction,ti\n")
            for k in range(1800):  # 30 min at 1 Hz, veering 250 -> 290 deg
                f.write(f"{k},{8 + math.sin(k / 120):.3f},{250 + 40 * k / 1800:.3f},0.06\n")
        config = os.path.join(tmp, "controller.yaml")
        with open(config, "w") as f:
            f.write(f"layout: {ROOT}/config/layouts/hornsrev1.yaml\n"
                    "control: {reoptimise_direction: 0.0, filter_seconds: 10.0}\n")
        subprocess.run([os.path.join(ROOT, "target", "release", "wakesteer"), "dry-run", "--config", config,
                        "--wind", wind, "-o", tmp], check=True, capture_output=True)
        seconds, evaluations = [], []
        with open(os.path.join(tmp, "dry_run_000.mcap"), "rb") as f:
            for _, channel, _, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                if channel.topic == "/wakesteer/decision" and not d.fallback:
                    seconds.append(d.compute_seconds)
                    evaluations.append(d.evaluations)
    s = np.array(seconds)
    print(f"Horns Rev 1, wake_model (niayifar, gq4x4), anytime, default budget: "
          f"{len(s)} decisions, latency p50 {np.percentile(s, 50):.3f} s, p99 {np.percentile(s, 99):.3f} s, "
          f"max {s.max():.3f} s; evaluations per decision median {int(np.median(evaluations))}")
    if np.percentile(s, 99) > 1.0:
        sys.exit("p99 decision latency above the 1 s target")


if __name__ == "__main__":
    main()
