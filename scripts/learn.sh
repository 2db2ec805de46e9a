#!/usr/bin/env bash
# Learning the farm from its own operation, end to end (docs/learning.md):
#   1. a campaign on the plant, an hour per seed, recorded, in two phases: half the hours of
#      random offsets (config/campaign.yaml), learned from (steps 2-4), then the rest steering
#      with that surrogate, dithered (config/dither.yaml); eight more random hours held out
#      (seeds 901-908, about 230 windows: fewer rank the models by chance);
#   2. a dataset of what the controller measured in both phases, and one of the held-out hours;
#   3. `calibrate`: the wake model's expansion scale, yaw loss exponent and vane bias;
#   4. `train --init --prior`: the residual surrogate fine-tuned over the calibrated prior;
#   5. the held-out hours predicted by each model, then the same unseen winds (other seeds)
#      through `simulate` with five controllers: greedy, the uncalibrated model, the
#      calibrated one, the fine-tuned surrogate and the oracle (the plant's truth).
# It writes DIR/summary.json and prints progress.
#
#   scripts/learn.sh --plant-config config/truth.yaml -o learn [--hours 8] [--eval-seeds "1001 1002"]
#                    [--steps 3000] [--jobs 2] [--campaign DIR]
# --campaign keeps the random hours in DIR (default DIR/campaign) and reuses those already
# there: runs of 4, 8, 12 and 16 hours on one DIR share their first hours (a learning curve).
# The dithered hours depend on what was learned from the first phase; they are redone in
# DIR/dither.
set -euo pipefail

usage() {
    sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
}

plant="" out="" hours=8 eval_seeds="1001 1002" steps=3000 jobs=2 campaign=
while [[ $# -gt 0 ]]; do
    case "$1" in
        --plant-config) plant="$2"; shift 2 ;;
        -o|--output) out="$2"; shift 2 ;;
        --hours) hours="$2"; shift 2 ;;
        --eval-seeds) eval_seeds="$2"; shift 2 ;;
        --steps) steps="$2"; shift 2 ;;
        --jobs) jobs="$2"; shift 2 ;;
        --campaign) campaign="$2"; shift 2 ;;
        -h|--help) usage ;;
        *) echo "learn.sh: unknown argument $1" >&2; usage ;;
    esac
done
[[ -n "$plant" && -n "$out" ]] || usage
[[ -f "$plant" ]] || { echo "learn.sh: no plant configuration $plant" >&2; exit 2; }
# Each phase's ten-minute blocks must fill a training, a validation and a test split (8/1/1).
[[ "$hours" =~ ^[0-9]+$ ]] && ((hours >= 4)) || {
    echo "learn.sh: --hours must be a whole number >= 4 (two hours a phase)" >&2
    exit 2
}
random_hours=$(((hours + 1) / 2)) dither_hours=$((hours / 2))
command -v jq > /dev/null || { echo "learn.sh: needs jq" >&2; exit 2; }

root="$(cd "$(dirname "$0")/.." && pwd)"
plant="$(cd "$(dirname "$plant")" && pwd)/$(basename "$plant")"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
campaign="${campaign:-$out/campaign}"
mkdir -p "$campaign"
campaign="$(cd "$campaign" && pwd)"
bin="$root/target/release/wakesteer"
started=$SECONDS
step() { printf '[%4ds] %s\n' $((SECONDS - started)) "$*"; }

step "building wakesteer (release)"
(cd "$root" && cargo build --release --bins --quiet)
cd "$root"
log="$out/log.txt"
: > "$log"

# An hour of the campaign: seed S drives the plant's wind and noise and the draws; the
# remaining arguments are simulate's. An hour already recorded (its summary is written last)
# is kept.
campaign_hour() {
    local seed="$1" dir="$2"
    shift 2
    [[ -f "$dir.json" ]] && return 0
    rm -rf "$dir"
    "$bin" simulate "$@" --plant-config "$plant" --minutes 60 \
        --seed "$seed" --exploration-seed "$seed" -o "$dir" --json "$dir.json" >> "$log"
}
export -f campaign_hour
export bin plant log

# dataset DIR REC...: the recordings' 60-s windows in 10-minute blocks, written to DIR;
# calibrate DATA OUT: the wake model fitted on DATA, written to OUT/calibrated.yaml (its
# remaining arguments are calibrate's); fine_tune DATA OUT: the surrogate fine-tuned on DATA over
# that calibration, in OUT/surrogate with its objective OUT/surrogate.yaml.
dataset() {
    local dir="$1"
    shift
    "$bin" dataset from-recordings "$@" --block-minutes 10 -o "$dir" --force
}
calibrate() {
    local data="$1" dir="$2"
    shift 2
    "$bin" calibrate --data "$data" -o "$dir/calibrated.yaml" "$@" | tee -a "$log"
}
fine_tune() {
    local data="$1" dir="$2"
    rm -rf "$dir/surrogate"
    "$bin" train --init models/wakesteer-residual --prior "$dir/calibrated.yaml" --data "$data" \
        --steps "$steps" --warmup 30 --lr 1e-3 --farm-loss-weight 2 --validate-every 500 \
        -o "$dir/surrogate" 2>> "$log" | tee -a "$log"
    printf 'kind: surrogate\nmodel: surrogate\n' > "$dir/surrogate.yaml"
}

step "campaign, phase 1: $random_hours h of random offsets ($jobs at a time), eight hours held out"
seeds=$(seq 101 $((100 + random_hours)))
held_out=$(seq 901 908)
printf '%s\n' $seeds $held_out | xargs -P "$jobs" -I{} bash -c \
    'campaign_hour {} "'"$campaign"'/s{}" --config config/campaign.yaml'
recordings=() held=()
for s in $seeds; do recordings+=("$campaign"/s$s/*.mcap); done
for s in $held_out; do held+=("$campaign"/s$s/*.mcap); done
dataset "$out/held-out" "${held[@]}" >> "$log"

step "campaign, phase 2: phase 1 learned, then $dither_hours h steering with it, dithered"
mkdir -p "$out/phase1"
dataset "$out/phase1/data" "${recordings[@]}" >> "$log"
calibrate "$out/phase1/data" "$out/phase1"
fine_tune "$out/phase1/data" "$out/phase1"
rm -rf "$out/dither"
mkdir -p "$out/dither"
seeds=$(seq 201 $((200 + dither_hours)))
printf '%s\n' $seeds | xargs -P "$jobs" -I{} bash -c 'campaign_hour {} "'"$out"'/dither/s{}" \
    --config config/dither.yaml --objective "'"$out"'/phase1/surrogate.yaml"'
for s in $seeds; do recordings+=("$out"/dither/s$s/*.mcap); done

step "a dataset of both phases"
dataset "$out/data" "${recordings[@]}" | tee -a "$log"

step "calibrating the wake model"
calibrate "$out/data" "$out" --json "$out/calibration.json"

step "fine-tuning the surrogate over the calibrated prior ($steps steps)"
rm -f "$out"/loop/surrogate-*.json "$out"/loop/calibrated-*.json
fine_tune "$out/data" "$out"

step "predicting the held-out hours"
# The uncalibrated model is config/controller.yaml's objective, the default.
objective() { [[ "$1" == uncalibrated ]] || printf -- '--objective\n%s\n' "$out/$1.yaml"; }
for m in uncalibrated calibrated surrogate; do
    mapfile -t o < <(objective "$m")
    "$bin" predict --data "$out/held-out" --all "${o[@]}" --json "$out/predict-$m.json" \
        | sed "s/^/$m: /" | tee -a "$log"
done

# One closed-loop hour of controller NAME on the unseen wind of seed S, kept if this DIR has
# run it on this plant (the calibrated and surrogate runs are redone with their models).
closed_loop() {
    local name="$1" seed="$2" out="$3" objective
    [[ -f "$out/loop/$name-$seed.json" ]] && return 0
    case "$name" in
        oracle) objective=(--oracle) ;;
        uncalibrated) objective=() ;;
        *) objective=(--objective "$out/$name.yaml") ;;
    esac
    "$bin" simulate --plant-config "$plant" --minutes 60 --seed "$seed" "${objective[@]}" \
        --json "$out/loop/$name-$seed.json" >> "$log"
}
export -f closed_loop

step "closed loop on seeds $eval_seeds: uncalibrated, calibrated, surrogate, oracle"
if [[ -f "$out/plant-config.yaml" ]] && ! cmp -s "$plant" "$out/plant-config.yaml"; then
    rm -rf "$out/loop"
fi
cp "$plant" "$out/plant-config.yaml"
mkdir -p "$out/loop"
for s in $eval_seeds; do
    for m in surrogate oracle calibrated uncalibrated; do echo "$m $s"; done
done | xargs -P "$jobs" -L 1 bash -c 'closed_loop "$0" "$1" "'"$out"'"'

step "summary"
gain() {  # energy over greedy [%] of controller $1 over every evaluation seed
    cat "$out"/loop/"$1"-*.json | jq -s '100 * ((map(.energy_steering_mwh) | add) / (map(.energy_greedy_mwh) | add) - 1)'
}
rmse() { jq '.farm_rmse_pct' "$out/predict-$1.json"; }
jq -n \
    --argjson hours "$hours" \
    --argjson kept "$(jq '.spec.windows.kept * .spec.windowing.average_seconds / 3600' "$out/data/manifest.json")" \
    --argjson model "$(rmse uncalibrated)" --argjson calibrated "$(rmse calibrated)" \
    --argjson surrogate "$(rmse surrogate)" \
    --argjson greedy "$(cat "$out"/loop/uncalibrated-*.json | jq -s 'map(.energy_greedy_mwh) | add')" \
    --argjson g_model "$(gain uncalibrated)" --argjson g_cal "$(gain calibrated)" \
    --argjson g_sur "$(gain surrogate)" --argjson g_oracle "$(gain oracle)" \
    --argjson calibration "$(jq '{turbulence, calibration}' "$out/calibration.json")" \
    --arg seeds "$eval_seeds" \
    '{hours_of_operation: $hours, hours_kept: $kept,
      prediction: {model: {farm_rmse_pct: $model}, calibrated: {farm_rmse_pct: $calibrated},
                   surrogate: {farm_rmse_pct: $surrogate}},
      closed_loop: {greedy_mwh: $greedy, model_gain_pct: $g_model, calibrated_gain_pct: $g_cal,
                    surrogate_gain_pct: $g_sur, oracle_gain_pct: $g_oracle,
                    evaluation_seeds: ($seeds | split(" ") | map(select(. != "") | tonumber))},
      calibration: $calibration}' > "$out/summary.json"
cat "$out/summary.json"
step "done: $out/summary.json"
