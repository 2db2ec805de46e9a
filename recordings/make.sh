#!/usr/bin/env bash
# Remakes the committed recordings and their golden replay summaries. Run from the project
# root with a release build (cargo build --release). The closed-loop one comes from DDS in
# lockstep sim time, so its decisions are the same from run to run (its file names and the
# setpoints published between decisions are not); each golden summary is of its file.
set -euo pipefail
bin=target/release/wakesteer
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The replay summaries score each decision against an anytime bound of this many evaluations.
bound=4000

# 1. The closed loop over loopback DDS: 10 sim-minutes of Horns Rev 1, veer and an outage.
$bin demo --plant-config recordings/sources/veer_outage.plant.yaml --minutes 10 -o "$tmp/demo"
mv "$tmp"/demo/wakesteer_*_000.mcap recordings/hornsrev1_veer_outage.mcap

# 2. A dry run (no DDS, deterministic inputs): the wind stops for 50 s, then one NaN message.
python3 - "$tmp/wind.csv" <<'PY'
import math, sys
rows = ["t,speed,direction,ti"]
for k in range(300):
    if 120 <= k < 170:
        continue  # the met mast goes quiet: stale wind after 30 s
    speed = "nan" if k == 200 else f"{8 + 0.5 * math.sin(k / 40):.3f}"
    rows.append(f"{k},{speed},{268 + 4 * math.sin(k / 90):.3f},0.06")
open(sys.argv[1], "w").write("\n".join(rows) + "\n")
PY
$bin dry-run --wind "$tmp/wind.csv" --unavailable WT40 -o "$tmp/dry"
mv "$tmp/dry/dry_run_000.mcap" recordings/hornsrev1_stale_wind.mcap

for name in hornsrev1_veer_outage hornsrev1_stale_wind; do
    $bin replay "recordings/$name.mcap" --bound-evaluations $bound --json "recordings/$name.replay.json"
done
