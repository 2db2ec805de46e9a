#!/usr/bin/env bash
# A farm of 500 turbines (docs/benchmarks.md, "Farms of 500 turbines"): a generated grid at
# 7 D under the plant's default wind, the controller's defaults but for the deficit cutoff.
#   0. cutoffs: one optimisation (anytime, 8,000 evaluations, 8 m/s, 270°) per cutoff, its
#      time, and its yaw's farm power in the exact model against the exact optimisation's;
#   1. decisions: `simulate` for --minutes with the cutoff and without (decision latency, energy);
#   2. live: the DDS demo in real time with turbine states at 10 Hz (lockstep and free-running),
#      and how far its decisions lag the states (scripts/backlog.py);
#   3. soak: `simulate` for --soak-hours (0: none) at --soak-budget evaluations a decision.
#      The session reads its resident memory right after each decision (the summary's hourly
#      `memory`, and `resident_growth`: the last hour's most over the first hour's); from
#      outside it is sampled every 20 s with the peak since the last sample, and the floor
#      (least sample) and peak of the first and last ten minutes of the steered run compared.
# It writes DIR/summary.json and prints progress.
#
#   scripts/scale.sh -o DIR [--cutoff 3.0e-3] [--minutes 60] [--live-minutes 5]
#                    [--soak-hours 24] [--soak-budget 1000] [--skip-exact]
set -euo pipefail

usage() {
    sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
}

out="" cutoff=3.0e-3 minutes=60 live_minutes=5 soak_hours=24 soak_budget=1000 exact=1
while [[ $# -gt 0 ]]; do
    case "$1" in
        -o|--output) out="$2"; shift 2 ;;
        --cutoff) cutoff="$2"; shift 2 ;;
        --minutes) minutes="$2"; shift 2 ;;
        --live-minutes) live_minutes="$2"; shift 2 ;;
        --soak-hours) soak_hours="$2"; shift 2 ;;
        --soak-budget) soak_budget="$2"; shift 2 ;;
        --skip-exact) exact=0; shift ;;
        -h|--help) usage ;;
        *) echo "scale.sh: unknown argument $1" >&2; usage ;;
    esac
done
[[ -n "$out" ]] || usage
command -v jq > /dev/null || { echo "scale.sh: needs jq" >&2; exit 2; }

root="$(cd "$(dirname "$0")/.." && pwd)"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
bin="$root/target/release/wakesteer"
python="$root/.venv/bin/python"
[[ -x "$python" ]] || python=python3
started=$SECONDS
say() { printf '[%5ds] %s\n' $((SECONDS - started)) "$*"; }

say "building wakesteer (release)"
(cd "$root" && cargo build --release --quiet)

say "layout: a grid of 500 turbines at 7 D"
"$bin" layout --style grid --turbines 500 --spacing-range 7 7.0001 --max-extent 400 --seed 1 \
    -o "$out/grid500.yaml" --plot "$out/grid500.png"
cat > "$out/controller.yaml" << EOF
layout: grid500.yaml
objective: {deficit_cutoff: $cutoff}
EOF
cat > "$out/controller_exact.yaml" << EOF
layout: grid500.yaml
EOF
cat > "$out/controller_soak.yaml" << EOF
layout: grid500.yaml
objective: {deficit_cutoff: $cutoff}
control: {budget_evaluations: $soak_budget}
EOF
# The default plant, less its Horns Rev 1 outage; the live runs publish at 10 Hz.
cat > "$out/plant.yaml" << EOF
layout: grid500.yaml
outages: []
EOF
cat > "$out/plant_10hz.yaml" << EOF
layout: grid500.yaml
outages: []
step: 0.1
publish_period: 0.1
EOF
cat > "$out/plant_10hz_free.yaml" << EOF
layout: grid500.yaml
outages: []
step: 0.1
publish_period: 0.1
lockstep: null
EOF

say "cutoffs: one optimisation each, its yaw scored by the exact model"
echo "cutoff,seconds,predicted_mw,exact_mw" > "$out/cutoffs.csv"
for c in none 1e-4 1e-3 3e-3 1e-2; do
    flag=()
    [[ $c != none ]] && flag=(--deficit-cutoff "$c")
    "$bin" optimise --layout "$out/grid500.yaml" --ws 8 --wd 270 --ti 0.06 --optimiser anytime \
        --budget-evaluations 8000 --yaw-min -25 --yaw-max 25 "${flag[@]}" --json > "$out/optimise_$c.json"
    # The chosen yaw as one row of a farm-power table: ws, wd, ti, then a column per turbine.
    jq -r '(["ws", "wd", "ti"] + .turbine_ids | join(",")), ([8, 270, 0.06] + .yaw | join(","))' \
        "$out/optimise_$c.json" > "$out/yaw_$c.csv"
    "$bin" farm-power --series "$out/yaw_$c.csv" --layout "$out/grid500.yaml" -o "$out/exact_$c.csv"
    exact_w=$(tail -1 "$out/exact_$c.csv" | awk -F, '{print $NF}')
    jq -r --arg c "$c" --argjson exact "$exact_w" \
        '[$c, .seconds, .farm_power / 1e6, $exact / 1e6] | join(",")' "$out/optimise_$c.json" \
        >> "$out/cutoffs.csv"
done
column -s, -t "$out/cutoffs.csv"

for run in cutoff exact; do
    [[ $run == exact && $exact == 0 ]] && continue
    config="$out/controller.yaml"
    [[ $run == exact ]] && config="$out/controller_exact.yaml"
    say "decisions: $minutes sim minutes, $run"
    "$bin" simulate --config "$config" --plant-config "$out/plant.yaml" --minutes "$minutes" \
        -o "$out/$run" --json "$out/$run.json" | tail -3
done

for live in 10hz 10hz_free; do
    say "live: the demo in real time for $live_minutes minutes, states at 10 Hz ($live)"
    ROS_LOCALHOST_ONLY=1 "$bin" demo --config "$out/controller.yaml" \
        --plant-config "$out/plant_$live.yaml" --speed 1 --minutes "$live_minutes" \
        -o "$out/live_$live" --json "$out/live_$live.json" | tail -3
    "$python" "$root/scripts/backlog.py" "$out/live_$live"/*.mcap --json "$out/backlog_$live.json"
done

soak=null
if ((soak_hours > 0)); then
    say "soak: $soak_hours sim hours at $soak_budget evaluations a decision, memory every 20 s"
    : > "$out/rss.tsv"
    "$bin" simulate --config "$out/controller_soak.yaml" --plant-config "$out/plant.yaml" \
        --minutes $((soak_hours * 60)) -o "$out/soak" --json "$out/soak.json" > "$out/soak.log" &
    pid=$!
    soak_started=$SECONDS
    # Columns: wall s, resident kB, peak resident kB since the last sample (then reset).
    while kill -0 $pid 2> /dev/null; do
        rss=$(awk '/VmRSS/ {r = $2} /VmHWM/ {h = $2} END {if (r) print r "\t" h}' \
            /proc/$pid/status 2> /dev/null || true)
        echo 5 > /proc/$pid/clear_refs 2> /dev/null || true
        [[ -n "$rss" ]] && printf '%d\t%s\n' $((SECONDS - soak_started)) "$rss" >> "$out/rss.tsv"
        sleep 20
    done
    wait $pid
    tail -3 "$out/soak.log"
    # The first ten minutes once the loop runs (from a minute in), and the last ten of the
    # steered run (its wall time, from the summary): the greedy twin's plant runs after it,
    # beside the steered trace.
    end_s=$(jq '.wall_seconds | floor' "$out/soak.json")
    span() { awk -v a="$1" -v b="$2" '$1 >= a && $1 <= b {
        if (!n++ || $2 < lo) lo = $2; if ($3 > hi) hi = $3 } END {print lo, hi}' "$out/rss.tsv"; }
    read -r start_floor start_peak < <(span 60 660)
    read -r end_floor end_peak < <(span $((end_s - 600)) "$end_s")
    say "soak: resident memory floor ${start_floor} -> ${end_floor} kB, peak ${start_peak} -> ${end_peak} kB"
    say "soak: after decisions, the last hour over the first: $(jq '100 * .resident_growth' "$out/soak.json") %"
    soak=$(jq --argjson sf "$start_floor" --argjson ef "$end_floor" \
        --argjson sp "$start_peak" --argjson ep "$end_peak" \
        '{sim_seconds, wall_seconds, decisions, latency_p50_s, latency_p99_s,
          after_decisions_first_hour: .memory[0], after_decisions_last_hour: .memory[-1],
          after_decisions_growth_pct: (100 * .resident_growth),
          rss_floor_start_kb: $sf, rss_floor_end_kb: $ef, rss_floor_growth_pct: (100 * ($ef - $sf) / $sf),
          rss_peak_start_kb: $sp, rss_peak_end_kb: $ep, rss_peak_growth_pct: (100 * ($ep - $sp) / $sp)}' \
        "$out/soak.json")
fi

jq -n --slurpfile c "$out/cutoff.json" \
    --slurpfile e "$( ((exact)) && echo "$out/exact.json" || echo /dev/null)" \
    --slurpfile l "$out/live_10hz.json" --slurpfile lb "$out/backlog_10hz.json" \
    --slurpfile f "$out/live_10hz_free.json" --slurpfile fb "$out/backlog_10hz_free.json" \
    --argjson cutoff "$cutoff" --argjson soak "$soak" '
    def loop: {sim_seconds, wall_seconds, gain, decisions, latency_p50_s, latency_p99_s, overruns};
    {turbines: 500, deficit_cutoff: $cutoff,
     decisions: {cutoff: ($c[0] | loop), exact: ($e[0] // null | if . then loop else null end)},
     live_10hz: {lockstep: (($l[0] | loop) + $lb[0]), free_running: (($f[0] | loop) + $fb[0])},
     soak: $soak}' \
    > "$out/summary.json"
cat "$out/summary.json"
say "done: $out/summary.json"
