#!/usr/bin/env bash
# A real Slurm test: installs Debian's slurm-wlm and munge if missing, starts a one-node
# cluster on loopback, submits a 4-shard dataset through scripts/submit_datagen.sh, waits for
# the dependent merge-and-verify job, checks the result equals an unsharded run, and shuts the
# cluster down. Fails with the reason when Slurm cannot start; it never skips silently.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
bin="${WAKESTEER_BIN:-$root/target/debug/wakesteer}"
fail() { echo "slurm test FAILED: $*" >&2; exit 1; }

if ! command -v slurmctld >/dev/null || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    [ "$(id -u)" = 0 ] || fail "slurm-wlm and munge are not installed and this is not root"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        slurmctld slurmd slurm-client munge) >/dev/null 2>&1 || fail "apt-get could not install slurm-wlm and munge"
fi

run="$(mktemp -d /tmp/wakesteer-slurm.XXXXXX)"
export SLURM_CONF="$run/slurm.conf"
host="$(hostname -s)"
cleanup() {
    scontrol shutdown >/dev/null 2>&1 || true
    sleep 1
    for pidfile in "$run"/slurmctld.pid "$run"/slurmd.pid "$run"/munged.pid; do
        [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
    done
    rm -rf "$run"
}
trap cleanup EXIT

# munge: a private key and socket, so that no system service is touched.
mkdir -p "$run/munge" "$run/state" "$run/spool"
dd if=/dev/urandom of="$run/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$run/munge"; chmod 400 "$run/munge/munge.key"
munged --force --key-file="$run/munge/munge.key" --socket="$run/munge/socket" \
    --pid-file="$run/munged.pid" --log-file="$run/munged.log" --seed-file="$run/munge/seed" \
    || fail "munged did not start: $(cat "$run/munged.log" 2>/dev/null)"

mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
cat > "$SLURM_CONF" <<CONF
ClusterName=wakesteer-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$run/munge/socket
CredType=cred/munge
StateSaveLocation=$run/state
SlurmdSpoolDir=$run/spool
SlurmctldPidFile=$run/slurmctld.pid
SlurmdPidFile=$run/slurmd.pid
SlurmctldLogFile=$run/slurmctld.log
SlurmdLogFile=$run/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start: $(tail -5 "$run/slurmctld.log" 2>/dev/null)"
slurmd -f "$SLURM_CONF" || fail "slurmd did not start: $(tail -5 "$run/slurmd.log" 2>/dev/null)"
for _ in $(seq 60); do
    sinfo -h -o %T 2>/dev/null | grep -q idle && break
    sleep 1
done
sinfo -h -o %T | grep -q idle || fail "the node never became idle: $(sinfo 2>&1; tail -5 "$run/slurmd.log")"

args="--kind enhanced --scenarios 12 --seed 7 --max-turbines 12 --population 10 --generations 4 --samples-per-scenario 5 --scenarios-per-file 2"
read -r array merge < <(WAKESTEER="$bin" "$root/scripts/submit_datagen.sh" 4 "$run/data" $args)
echo "submitted array job $array (4 shards) and merge job $merge"
for _ in $(seq 300); do
    [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
    sleep 1
done
[ -z "$(squeue -h -j "$array,$merge")" ] || fail "jobs still queued after 300 s: $(squeue)"
state=$(scontrol show job "$merge" | grep -o 'JobState=[A-Z]*')
[ "$state" = "JobState=COMPLETED" ] || fail "merge job $state: $(cat "$run"/data/wakesteer-*.out 2>/dev/null)"
grep -q "OK, 6 files, 12 scenarios" "$run"/data/wakesteer-merge-*.out || fail "verify did not pass: $(cat "$run"/data/wakesteer-merge-*.out)"

# $args is a list of words.
# shellcheck disable=SC2086
"$bin" datagen $args -o "$run/unsharded" >/dev/null
diff -r "$run/unsharded" "$run/data/merged" || fail "the merged cluster dataset differs from an unsharded run"
echo "slurm test passed: 4 shards on Slurm, merged and verified, identical to the unsharded run"
