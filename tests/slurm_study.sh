#!/usr/bin/env bash
# A study on a real Slurm cluster of one node, started here in a temporary folder (munged,
# slurmctld and slurmd, on their own socket and ports): the 4-task array of Monte Carlo
# shards that scripts/slurm/study.sbatch runs, the dependent merge of merge.sbatch, and the
# merged study compared with the same study run in one piece, run by run.
set -euo pipefail
source_dir="$1" cli="$2" work="$3"
if [ "$(id -u)" -ne 0 ]; then
  echo "slurm_study: slurmd needs root; skipped"
  exit 77
fi
for tool in munged slurmctld slurmd sbatch; do
  command -v "$tool" >/dev/null || { echo "slurm_study: $tool missing (scripts/setup.sh installs slurm-wlm and munge)"; exit 1; }
done
rm -rf "$work"
mkdir -p "$work"/{munge,spool,state,out}
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

# munged as its own user, on a private socket.
chown munge:munge "$work/munge"
setpriv --reuid=munge --regid=munge --init-groups munged -F --socket="$work/munge/socket" \
  --pid-file="$work/munge/pid" --log-file="$work/munge/log" --seed-file="$work/munge/seed" >"$work/munged.out" 2>&1 &
pids+=($!)

conf="$work/slurm.conf"
node="$(slurmd -C | head -1 | sed -e 's/^NodeName=[^ ]*/NodeName=localhost/' -e 's/ UpTime=.*//')"
cat >"$conf" <<CONF
ClusterName=spacearm-test
SlurmctldHost=localhost
SlurmctldPort=6917
SlurmdPort=6918
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge/socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerParameters=batch_sched_delay=0
MailProg=/bin/true
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
$node State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$conf"
for _ in $(seq 50); do [ -S "$work/munge/socket" ] && break; sleep 0.1; done
slurmctld -D -c -f "$conf" >"$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$conf" >"$work/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && break
  sleep 0.2
done
sinfo -h -o %t | grep -q idle || { echo "slurm_study: the node did not come up"; tail "$work"/*.log; exit 1; }

scenario="$source_dir/resources/scenarios/paper_square_montecarlo.json"
study=(--runs 8 --controllers msac:dynamic_inverse,msac:geometric_transpose --set simulation.duration=2)
export SPACEARM_CLI="$cli"
cd "$work"
array=$(sbatch --parsable --array=1-4 "$source_dir/scripts/slurm/study.sbatch" montecarlo "$scenario" "$work/out" "${study[@]}")
timeout 300 sbatch --wait --parsable --dependency="afterok:$array" "$source_dir/scripts/slurm/merge.sbatch" "$work/out" >/dev/null \
  || { echo "slurm_study: the merge job failed"; cat "$work"/slurm-*.out; exit 1; }
echo "array job $array: $(ls -d "$work"/out/shard-* | wc -l) shards merged"

"$cli" montecarlo "$scenario" --out "$work/whole" "${study[@]}" >/dev/null
# Every column but the timing ones (they measure the machine, not the study).
untimed() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) keep[i] = $i !~ /^ctrl_/ && $i != "real_time_factor" }
           { line = ""; for (i = 1; i <= NF; ++i) if (keep[i]) line = line $i ","; print line }' "$1"
}
diff <(untimed "$work/whole/montecarlo.csv") <(untimed "$work/out/montecarlo.csv")
test "$(($(wc -l <"$work/out/montecarlo.csv") - 1))" -eq 16
echo "the merged study equals the unsharded one: 16 runs"
