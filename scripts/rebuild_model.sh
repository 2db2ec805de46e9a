#!/usr/bin/env bash
# Rebuilds the graph-transformer surrogate (models/wakesteer-cpu) from nothing, by the path
# it was reached on: every dataset it learned from, each training stage, each growth into a
# wider preset, and each average of weights ("soup"), in order. docs/surrogate.md says why.
#
#   scripts/rebuild_model.sh [--smoke] [WORK_DIR]     (default WORK_DIR: rebuild/)
#
# The full run takes about a day on the 2-core development machine. It is resumable:
# a finished dataset or stage is skipped, and an interrupted training run resumes from its
# checkpoint. The result lands in WORK_DIR/shipped; models/ is never touched. It follows the
# shipped model's recipe with today's code, so its weights are not the shipped ones to the
# bit: some early stages ran in sittings (a resume restarts AdamW's moments) and on older
# architectures that were converted in place.
#
# --smoke cuts every dataset to a few scenarios and every run to a few steps, so the whole
# chain (datasets, on-policy rounds, growths, soups) runs in minutes; its model is useless.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

smoke=false
if [ "${1:-}" = "--smoke" ]; then
    smoke=true
    shift
fi
work=$(realpath -m "${1:-rebuild}")
mkdir -p "$work/data"
cd "$work"

cargo build --release --bins --manifest-path "$root/Cargo.toml" >&2
bin=$root/target/release/wakesteer
python=$("$root/scripts/python_env.sh" test)

# In a smoke run, the values of these flags are replaced.
smoke_values=(--scenarios 20 --population 6 --generations 2 --samples-per-scenario 4
              --scenarios-per-file 10 --steps 4 --warmup 1 --validate-every 2)

# Prints "$@" with the smoke values in place of the given ones (as is in a full run).
cut_down() {
    local args=("$@") i j
    if $smoke; then
        for ((i = 0; i < ${#args[@]} - 1; i++)); do
            for ((j = 0; j < ${#smoke_values[@]}; j += 2)); do
                if [ "${args[i]}" = "${smoke_values[j]}" ]; then
                    args[i + 1]=${smoke_values[j + 1]}
                fi
            done
        done
        # Flags the command leaves at their defaults get the smoke values too: the GA of an
        # enhanced set, a run's validation.
        if [[ " ${args[*]} " == *" --kind enhanced "* && " ${args[*]} " != *" --population "* ]]; then
            args+=(--population 6 --generations 2 --samples-per-scenario 4)
        fi
        if [ "${args[0]}" = train ]; then
            for flag in --warmup --validate-every; do
                if [[ " ${args[*]} " != *" $flag "* ]]; then
                    args+=("$flag" 1)
                fi
            done
        fi
    fi
    printf '%s\0' "${args[@]}"
}

# data NAME DATAGEN_ARGS...: the dataset data/NAME, unless it is complete already.
data() {
    local name=$1
    shift
    if [ -f "data/$name/manifest.json" ]; then
        return
    fi
    echo "== data/$name" >&2
    rm -rf "data/$name"
    local args
    mapfile -d '' args < <(cut_down datagen "$@" -o "data/$name")
    "$bin" "${args[@]}"
}

# train NAME TRAIN_ARGS...: the model NAME, unless it finished already (its `done` file).
train() {
    local name=$1
    shift
    if [ -f "$name/done" ]; then
        return
    fi
    echo "== $name" >&2
    local args
    mapfile -d '' args < <(cut_down train "$@" -o "$name")
    "$bin" "${args[@]}"
    touch "$name/done"
}

# mirror SRC DST on|off: a copy of model SRC with mirror averaging switched on or off.
mirror() {
    rm -rf "$2"
    mkdir -p "$2"
    cp "$1/model.safetensors" "$1/config.json" "$1/metrics.json" "$2/"
    "$python" - "$2/config.json" "$3" <<'PY'
import json, sys
path, state = sys.argv[1], sys.argv[2] == "on"
config = json.load(open(path))
config["model"]["mirror_average"] = state
json.dump(config, open(path, "w"), indent=2)
PY
}

# soup NAME MODEL...: the mean of the models' weights (scripts/average_weights.py).
soup() {
    local name=$1
    shift
    if [ ! -f "$name/model.safetensors" ]; then
        echo "== $name: the mean of $*" >&2
        "$python" "$root/scripts/average_weights.py" "$name" "$@"
    fi
}

# The datasets of the paper's sampling and of deep wakes.
data standard --kind standard --scenarios 60000 --seed 11
data enhanced --kind enhanced --scenarios 1500 --seed 12
data standard-deep --kind standard --sampling deep-wakes --scenarios 60000 --seed 21
data enhanced-deep --kind enhanced --sampling deep-wakes --scenarios 1500 --seed 22
DEEP=(data/standard data/enhanced data/standard-deep data/enhanced-deep)

# Stage 1: the paper's sampling, the cpu preset. Stage 2: all four sets. Stage 3: trained on
# at a lower rate (it grew into wake cones and messages, which today's cpu preset has).
export RAYON_NUM_THREADS=2
train stage1 --data data/standard data/enhanced --preset cpu --steps 6000 --validate-every 500
train stage2 --data "${DEEP[@]}" --init stage1 --steps 7500 --warmup 200 --lr 5e-4 \
    --validate-every 500
train stage3 --data "${DEEP[@]}" --init stage2 --steps 6500 --lr 1e-4 --warmup 300

# On-policy rounds: GA runs on a stage's own model, labelled by the wake model.
onpolicy=(--kind enhanced --ga-backend surrogate --population 30 --generations 30
          --samples-per-scenario 30 --scenarios-per-file 40)
data on-policy "${onpolicy[@]}" --sampling deep-wakes --model stage3 --scenarios 240 --seed 31
train stage4 --data "${DEEP[@]}" data/on-policy data/on-policy data/on-policy --init stage3 \
    --steps 3500 --lr 5e-5 --warmup 200

data standard-align --kind standard --sampling alignments --scenarios 60000 --seed 41
data enhanced-align --kind enhanced --sampling alignments --scenarios 1500 --seed 42
data on-policy-2 "${onpolicy[@]}" --sampling deep-wakes --model stage4 --scenarios 240 --seed 32
OP3=(data/on-policy data/on-policy data/on-policy data/on-policy-2 data/on-policy-2
     data/on-policy-2)
train stage6 --data "${DEEP[@]}" "${OP3[@]}" data/standard-align data/enhanced-align \
    --init stage4 --steps 4000 --lr 5e-5 --warmup 200

lowti=(--sampling alignments --ws-range 8 12 --ti-range 0.05 0.08)
data standard-lowti --kind standard "${lowti[@]}" --scenarios 60000 --seed 51
data enhanced-lowti --kind enhanced "${lowti[@]}" --scenarios 1500 --seed 52
OP4=(data/on-policy data/on-policy data/on-policy data/on-policy data/on-policy-2
     data/on-policy-2 data/on-policy-2 data/on-policy-2)
SETS7=(data/standard-align data/enhanced-align data/standard-lowti data/enhanced-lowti)
train stage7 --data "${DEEP[@]}" "${OP4[@]}" "${SETS7[@]}" --init stage6 --steps 2500 \
    --lr 4e-5 --warmup 100

data on-policy-3 "${onpolicy[@]}" --sampling alignments --model stage7 --min-turbines 40 \
    --max-turbines 100 --ws-range 8 12 --ti-range 0.05 0.10 --scenarios 160 --seed 33
OP3x8=(data/on-policy-3 data/on-policy-3 data/on-policy-3 data/on-policy-3 data/on-policy-3
       data/on-policy-3 data/on-policy-3 data/on-policy-3)
train stage8 --data "${DEEP[@]}" "${OP4[@]}" "${OP3x8[@]}" "${SETS7[@]}" --init stage7 \
    --steps 2500 --lr 4e-5 --warmup 100 --validate-every 500

# Regular grids, then grids at 4-10 D and GA runs on them.
grids=(--styles grid --sampling alignments --min-turbines 20 --ws-range 8 12 --ti-range 0.05 0.10)
data grid-align --kind standard "${grids[@]}" --scenarios 40000 --seed 61
data grid-align-enhanced --kind enhanced "${grids[@]}" --scenarios 1500 --seed 62
train stage10 --data "${DEEP[@]}" "${OP4[@]}" "${OP3x8[@]}" "${SETS7[@]}" data/grid-align \
    data/grid-align data/grid-align-enhanced --init stage8 --steps 3000 --lr 5e-5 --warmup 100 \
    --validate-every 500

wide=(--styles grid --spacing-range 4 10 --sampling alignments --min-turbines 20 --ws-range 8 12
      --ti-range 0.05 0.10)
data grid-wide --kind standard "${wide[@]}" --scenarios 40000 --seed 71
data grid-wide-enhanced --kind enhanced "${wide[@]}" --scenarios 1500 --seed 72
data on-policy-grid "${onpolicy[@]}" --styles grid --spacing-range 4 10 --sampling alignments \
    --model stage10 --min-turbines 40 --max-turbines 100 --ws-range 8 12 --ti-range 0.05 0.10 \
    --scenarios 160 --seed 36
OPGx8=(data/on-policy-grid data/on-policy-grid data/on-policy-grid data/on-policy-grid
       data/on-policy-grid data/on-policy-grid data/on-policy-grid data/on-policy-grid)
train stage11 --data "${DEEP[@]}" "${OP4[@]}" "${OP3x8[@]}" "${SETS7[@]}" data/grid-align \
    data/grid-wide data/grid-wide data/grid-align-enhanced data/grid-wide-enhanced "${OPGx8[@]}" \
    --init stage10 --steps 4000 --lr 5e-5 --warmup 100 --validate-every 500

# Grids like Horns Rev 1 (Horns Rev 1 itself is never in the data).
hr=(--styles grid --spacing-range 6 8 --sampling alignments --min-turbines 60 --max-turbines 100
    --ws-range 7 11 --ti-range 0.05 0.08)
data on-policy-hr "${onpolicy[@]}" "${hr[@]}" --model stage11 --scenarios 160 --seed 37
OPHx10=()
for _ in $(seq 10); do OPHx10+=(data/on-policy-hr); done
BASE12=(data/standard-align data/standard-lowti data/grid-align data/grid-wide data/grid-wide)
train stage12 --data "${DEEP[@]}" "${BASE12[@]}" "${OPHx10[@]}" --init stage11 --steps 1000 \
    --lr 3e-5 --warmup 50 --validate-every 500

# The sets that stage 12's branches made, which the path on uses: the wake GA on grids like
# Horns Rev 1, zero- and random-yaw samples there, and two on-policy rounds of stage 12.
data enhanced-hr --kind enhanced "${hr[@]}" --scenarios 400 --seed 38
data enhanced-hr-2 --kind enhanced "${hr[@]}" --scenarios 800 --seed 39
data standard-hr --kind standard "${hr[@]}" --scenarios 40000 --seed 81
data on-policy-hr12 "${onpolicy[@]}" "${hr[@]}" --model stage12 --scenarios 80 --seed 40
data on-policy-hr12-strong --kind enhanced --ga-backend surrogate "${hr[@]}" --model stage12 \
    --scenarios 24 --population 100 --generations 50 --samples-per-scenario 30 \
    --scenarios-per-file 8 --seed 41
OPH12x10=()
for _ in $(seq 10); do OPH12x10+=(data/on-policy-hr12); done
STRONGx20=()
for _ in $(seq 20); do STRONGx20+=(data/on-policy-hr12-strong); done
MIX18=("${DEEP[@]}" "${BASE12[@]}" "${OPH12x10[@]}" "${STRONGx20[@]}" data/enhanced-hr
       data/enhanced-hr-2 data/standard-hr data/standard-hr)

# Deflected wake cones, the wake prior, its Niayifar channel (each grown in at zero).
train stage18 --data "${MIX18[@]}" --init stage12 --grow --preset cpu-deflected --steps 4000 \
    --lr 5e-5 --warmup 100 --validate-every 500
train stage20 --data "${MIX18[@]}" --init stage18 --grow --preset cpu-prior --steps 4000 \
    --lr 5e-5 --warmup 100 --validate-every 500
train stage21 --data "${MIX18[@]}" --init stage20 --grow --preset cpu-prior-ti --steps 1500 \
    --lr 5e-5 --warmup 100 --validate-every 500

# Low turbulence around the sweeps' TI 0.05.
lowti2=(--sampling alignments --ti-range 0.03 0.07)
data standard-hr-lowti --kind standard "${lowti2[@]}" --styles grid --spacing-range 6 8 \
    --min-turbines 60 --max-turbines 100 --ws-range 7 13 --scenarios 40000 --seed 91
data standard-lowti2 --kind standard "${lowti2[@]}" --ws-range 7 15 --scenarios 60000 --seed 92
data grid-lowti --kind standard "${lowti2[@]}" --styles grid --spacing-range 4 10 \
    --min-turbines 20 --ws-range 7 13 --scenarios 40000 --seed 93
LOWTIx2=(data/standard-hr-lowti data/standard-hr-lowti data/standard-lowti2 data/standard-lowti2
         data/grid-lowti data/grid-lowti)
train stage22 --data "${MIX18[@]}" "${LOWTIx2[@]}" --init stage21 --steps 2000 --lr 5e-5 \
    --warmup 100 --validate-every 500

# Near-wake strings; from here on the mix drops stage 12's on-policy rounds.
strings=(--styles single-string multiple-string parallel-string)
near=("${strings[@]}" --spacing-range 2.5 3.5 --sampling deep-wakes)
data standard-near --kind standard "${near[@]}" --scenarios 60000 --seed 101
data enhanced-near --kind enhanced "${near[@]}" --scenarios 1500 --seed 102
MIX=("${DEEP[@]}" "${BASE12[@]}" data/enhanced-hr data/enhanced-hr-2 data/standard-hr
     data/standard-hr "${LOWTIx2[@]}")
NEARx3=(data/standard-near data/standard-near data/standard-near data/enhanced-near
        data/enhanced-near data/enhanced-near)
train stage26 --data "${MIX[@]}" "${NEARx3[@]}" --init stage22 --steps 1500 --lr 5e-5 \
    --warmup 100 --validate-every 500
MIX+=(data/standard-near data/enhanced-near)
train stage27 --data "${MIX[@]}" --init stage26 --steps 500 --lr 3e-5 --warmup 50 \
    --validate-every 500
train stage30 --data "${MIX[@]}" --init stage27 --steps 800 --lr 3e-5 --warmup 50 \
    --validate-every 500

# Rotor-averaged prior channels (grown from the mirror-averaged copy that was shipped), the
# prior's weights moved onto them, then the prior's thrust from the ct curve.
mirror stage30 stage30-mirrored on
train stage32 --data "${MIX[@]}" --init stage30-mirrored --grow --preset cpu-prior-rotor \
    --steps 1200 --lr 5e-5 --warmup 100 --validate-every 400
if [ ! -f stage34-init/model.safetensors ]; then
    "$python" "$root/scripts/diagnostics/prior_to_rotor.py" stage32 stage34-init
fi
train stage34 --data "${MIX[@]}" --init stage34-init --steps 1200 --lr 5e-5 --warmup 100 \
    --validate-every 400
train stage36 --data "${MIX[@]}" --init stage34 --grow --preset cpu-prior-thrust --steps 1200 \
    --lr 5e-5 --warmup 100 --validate-every 400

# sets NAME SEED DATAGEN_ARGS...: data/standard-NAME (60,000 scenarios, seed SEED) and
# data/enhanced-NAME (1,500, seed SEED + 1), each listed twice in the mix from here on.
sets() {
    local name=$1 seed=$2
    shift 2
    data "standard-$name" --kind standard "$@" --scenarios 60000 --seed "$seed"
    data "enhanced-$name" --kind enhanced "$@" --scenarios 1500 --seed $((seed + 1))
    MIX+=("data/standard-$name" "data/standard-$name" "data/enhanced-$name"
          "data/enhanced-$name")
}

# Strings near rated, more near-wake strings, strings above rated.
rated=("${strings[@]}" --spacing-range 2.5 5 --sampling deep-wakes --ws-range 12 15)
sets rated 111 "${rated[@]}"
train stage37 --data "${MIX[@]}" --init stage36 --steps 1200 --lr 5e-5 --warmup 100 \
    --validate-every 400
data standard-near2 --kind standard "${near[@]}" --scenarios 60000 --seed 121
data enhanced-near2 --kind enhanced "${near[@]}" --scenarios 1500 --seed 122
MIX+=(data/standard-near2 data/enhanced-near2)
train stage38 --data "${MIX[@]}" --init stage37 --steps 1800 --lr 5e-5 --warmup 100 \
    --validate-every 600
above=("${strings[@]}" --spacing-range 2.5 5 --sampling deep-wakes --ws-range 14 17)
sets above 141 "${above[@]}"
train stage40 --data "${MIX[@]}" --init stage38 --steps 1500 --lr 5e-5 --warmup 100 \
    --validate-every 500
mirror stage40 stage40-mirrored on
mirror stage38 stage38-mirrored on
soup stage41 stage40-mirrored stage38-mirrored

# From here each stage is two runs in two batch orders (seeds), averaged; a run starts from
# the last soup with its mirror average off.
# pair A B SEED_A SEED_B INIT TRAIN_ARGS...: runs A and B from INIT.
pair() {
    local a=$1 b=$2 seed_a=$3 seed_b=$4 init=$5
    shift 5
    train "$a" --init "$init" "$@" --seed "$seed_a"
    train "$b" --init "$init" "$@" --seed "$seed_b"
    mirror "$a" "$a-mirrored" on
    mirror "$b" "$b-mirrored" on
}
run=(--steps 1500 --lr 5e-5 --warmup 100 --validate-every 500)

long=("${strings[@]}" --spacing-range 2.5 4 --sampling deep-wakes --ws-range 13 16
      --min-turbines 20)
sets long 151 "${long[@]}"
mirror stage41 stage41-plain off
pair stage43 stage44 3 4 stage41-plain --data "${MIX[@]}" "${run[@]}"
soup stage45 stage43-mirrored stage44-mirrored

highti=("${strings[@]}" --spacing-range 2.5 5 --sampling deep-wakes --ws-range 7.5 16
        --ti-range 0.12 0.20)
sets highti 161 "${highti[@]}"
mirror stage45 stage45-plain off
pair stage46 stage47 5 6 stage45-plain --data "${MIX[@]}" "${run[@]}"
soup stage48 stage46-mirrored stage47-mirrored

short=("${strings[@]}" --spacing-range 2.5 4 --sampling deep-wakes --ws-range 7.5 16
       --ti-range 0.03 0.08 --max-turbines 40)
sets lowti-short 171 "${short[@]}"
mirror stage48 stage48-plain off
train stage49 --data "${MIX[@]}" --init stage48-plain "${run[@]}" --seed 7

ratedlow=("${strings[@]}" --spacing-range 2.5 4 --sampling deep-wakes --ws-range 13 16
          --ti-range 0.03 0.08 --max-turbines 40)
sets rated-lowti 181 "${ratedlow[@]}"
pair stage50 stage51 8 9 stage49 --data "${MIX[@]}" "${run[@]}"
soup stage52 stage50-mirrored stage51-mirrored

# Tight strings, on one thread each (two runs side by side used both cores).
export RAYON_NUM_THREADS=1
tight=("${strings[@]}" --spacing-range 2.5 3 --sampling deep-wakes --ws-range 8 16
       --ti-range 0.03 0.13 --max-turbines 40)
sets tight 191 "${tight[@]}"
mirror stage52 stage52-plain off
pair stage53 stage54 10 11 stage52-plain --data "${MIX[@]}" "${run[@]}"
soup soup-53-54 stage53-mirrored stage54-mirrored

tight2=("${strings[@]}" --spacing-range 2.5 3 --sampling deep-wakes --ws-range 8 15.5
        --ti-range 0.05 0.15 --max-turbines 40)
sets tight2 193 "${tight2[@]}"
mirror soup-53-54 soup-53-54-plain off
pair stage55 stage56 12 13 soup-53-54-plain --data "${MIX[@]}" "${run[@]}"
soup stage57 stage53-mirrored stage55-mirrored stage56-mirrored

# Grown into the prior's own power (its decoder's output layer zeroed, so it starts from the
# prior alone), then trained on; shipped mirror-averaged.
mirror stage57 stage57-plain off
train stage62 --data "${MIX[@]}" --init stage57-plain --preset cpu-prior-power --grow \
    "${run[@]}" --seed 16
mirror stage62 shipped on
echo "rebuilt: $work/shipped" >&2
