#!/usr/bin/env bash
# Integration test: a one-node Slurm cluster on localhost (munge, slurmctld, slurmd from Debian's
# slurm-wlm and munge; recipe in docs/cluster.md) runs tools/slurm/generate.sbatch as a 2-task
# array into one dataset folder; the result must equal a one-process run byte for byte. The
# daemons started here are stopped by pid on exit.
set -u
prolit=$(readlink -f "$1")
src=$(readlink -f "$2")
for tool in munged slurmctld slurmd sbatch sinfo; do
  command -v "$tool" >/dev/null || [ -x "/usr/sbin/$tool" ] || { echo "FAIL - $tool is not installed (setup.sh installs slurm-wlm and munge)"; exit 1; }
done
[ "$(id -u)" = 0 ] || { echo "FAIL - the Slurm test starts daemons and needs root"; exit 1; }
dir=$(mktemp -d /tmp/prolit_slurm.XXXXXX)
chmod 755 "$dir"
pids=()
cleanup() {
  for f in "$dir/slurmd.pid" "$dir/slurmctld.pid"; do [ -f "$f" ] && kill "$(cat "$f")" 2>/dev/null; done
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  sleep 1
  rm -rf "$dir"
}
trap cleanup EXIT
mkdir -p "$dir"/{state,spool,log,munge,out}
cpus=$(/usr/sbin/slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' | head -1)
cat > "$dir/slurm.conf" <<CONF
ClusterName=prolittest
SlurmctldHost=localhost
SlurmUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=prolittest Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
# Our own munged on a private socket, so an existing munge installation is left alone.
chown munge:munge "$dir/munge"
[ -f /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || /usr/sbin/create-munge-key -f; }
runuser -u munge -- /usr/sbin/munged --socket="$dir/munge/munge.socket" --pid-file="$dir/munge/munged.pid" \
  --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed" || { echo "FAIL - munged did not start"; exit 1; }
for i in $(seq 50); do [ -f "$dir/munge/munged.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$dir/munge/munged.pid")")
# Point Slurm's auth plugin at that socket.
sed -i "s|^AuthType=auth/munge|AuthType=auth/munge\nAuthInfo=socket=$dir/munge/munge.socket|" "$dir/slurm.conf"
/usr/sbin/slurmctld -f "$SLURM_CONF" || { echo "FAIL - slurmctld did not start"; cat "$dir/log/slurmctld.log"; exit 1; }
/usr/sbin/slurmd -f "$SLURM_CONF" -N localhost || { echo "FAIL - slurmd did not start"; cat "$dir/log/slurmd.log"; exit 1; }
up=0
for i in $(seq 60); do sinfo -h -o %T 2>/dev/null | grep -q idle && { up=1; break; }; sleep 1; done
[ "$up" = 1 ] || { echo "FAIL - the node did not come up"; tail -20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log"; exit 1; }
echo "ok   - one-node Slurm cluster is up"

scn="$src/tests/generator/data/small.json"
args=(--scenario "$scn" --frames 6 --seed 31)
cd "$dir/out"
PROLIT="$prolit" sbatch --wait --array=0-1 --cpus-per-task=1 --output="$dir/out/task_%a.log" \
  "$src/tools/slurm/generate.sbatch" "${args[@]}" --out "$dir/out/cluster" >/dev/null
rc=$?
[ "$rc" = 0 ] || { echo "FAIL - the array job failed (rc $rc)"; cat "$dir"/out/task_*.log; exit 1; }
echo "ok   - 2-task array finished"
grep -q "shard 0 of 2" "$dir/out/task_0.log" && grep -q "shard 1 of 2" "$dir/out/task_1.log" ||
  { echo "FAIL - tasks did not take their shards from Slurm"; cat "$dir"/out/task_*.log; exit 1; }
echo "ok   - each task took its shard from SLURM_ARRAY_TASK_ID/COUNT"
"$prolit" generate "${args[@]}" --out "$dir/out/single" --threads 2 >/dev/null 2>&1
same=1
diff -r "$dir/out/cluster/frames" "$dir/out/single/frames" >/dev/null || same=0
for f in manifest.json dataset.json scenario.json; do cmp -s "$dir/out/cluster/$f" "$dir/out/single/$f" || same=0; done
[ "$same" = 1 ] || { echo "FAIL - the cluster dataset differs from the one-process run"; exit 1; }
echo "ok   - cluster dataset equals the one-process run byte for byte"
"$prolit" validate "$dir/out/cluster" >/dev/null || { echo "FAIL - cluster dataset does not validate"; exit 1; }
echo "ok   - cluster dataset validates"
echo "0 failure(s)"
