#!/usr/bin/env bash
# start-slurm.sh - a single-node SLURM (Debian slurm-wlm + munge) on 127.0.0.1 for shakerdeck's batch tests.
#
# Run as root. Installs slurmctld, slurmd, slurm-client and munge with apt-get when missing, writes
# /etc/slurm/slurm.conf for this host, starts munged (unless one already answers), slurmctld and slurmd in the
# foreground-mode-backgrounded way (no systemd), records their pids and waits, bounded, until sinfo shows the
# node idle.  Stop with stop-slurm.sh (same SLURM_LOCAL_DIR).
#
# Environment:
#   SLURM_LOCAL_DIR     state, logs and pid files (default /tmp/shakerdeck-slurm)
#   SLURM_IDLE_TIMEOUT  seconds to wait for the node to become idle (default 60)
set -euo pipefail

base=${SLURM_LOCAL_DIR:-/tmp/shakerdeck-slurm}
timeout=${SLURM_IDLE_TIMEOUT:-60}
pids=$base/pids logs=$base/logs spool=$base/spool
host=$(hostname -s)

fail() { echo "start-slurm: error: $*" >&2; exit 1; }

# pid_alive FILE NAME: the pid in FILE is a live, non-zombie process whose comm is NAME
pid_alive() {
  started_alive "$1" && [ "$(cat "/proc/$(cat "$1")/comm" 2>/dev/null)" = "$2" ]
}

# started_alive FILE: the pid in FILE, a daemon this script has just started, is a live, non-zombie process. Its
# comm is not checked: right after `nohup daemon &` the child can still be the forked shell or nohup before the
# exec (seen on a loaded machine), and a pid file this run has written cannot point to a reused pid yet.
started_alive() {
  local pid
  pid=$(cat "$1" 2>/dev/null) || return 1
  [ -n "$pid" ] && [ -r "/proc/$pid/stat" ] || return 1
  ! awk '{exit ($3 == "Z") ? 0 : 1}' "/proc/$pid/stat"
}

# retry SECONDS WHAT CMD...: run CMD every 0.25 s until it succeeds or SECONDS pass
retry() {
  local secs=$1 what=$2; shift 2
  local end=$((SECONDS + secs))
  while [ $SECONDS -lt $end ]; do "$@" >/dev/null 2>&1 && return 0; sleep 0.25; done
  fail "$what did not come up within ${secs}s"
}

port_busy() { ss -ltn "sport = :$1" 2>/dev/null | grep -q LISTEN; }

[ "$(id -u)" = 0 ] || fail "must run as root (slurmd and munged need it)"

need_install=0
for cmd in slurmctld slurmd sbatch squeue sinfo munged munge; do
  command -v "$cmd" >/dev/null 2>&1 || need_install=1
done
if [ $need_install = 1 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null || fail "apt-get update failed"
  apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null \
    || fail "apt-get install slurmctld slurmd slurm-client munge failed"
fi

mkdir -p "$pids" "$logs"
if pid_alive "$pids/slurmctld.pid" slurmctld && pid_alive "$pids/slurmd.pid" slurmd; then
  echo "start-slurm: already running (slurmctld $(cat "$pids/slurmctld.pid"), slurmd $(cat "$pids/slurmd.pid"))"
else
  # a just-stopped slurmctld's helper (slurmscriptd) may hold its port for a moment: wait up to 10 s
  for port in 6817 6818; do
    for _ in $(seq 40); do port_busy $port || break; sleep 0.25; done
    port_busy $port && fail "port $port is in use: another SLURM is running; stop it first"
  done
  rm -rf "$spool"
  mkdir -p "$spool/slurmctld" "$spool/slurmd" /etc/slurm

  # munge: one shared key; reuse a munged that already answers
  mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge
  [ -s /etc/munge/munge.key ] || mungekey --create --keyfile=/etc/munge/munge.key
  chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge
  chmod 700 /etc/munge /var/log/munge
  chmod 600 /etc/munge/munge.key
  chmod 711 /var/lib/munge
  chmod 755 /run/munge
  if ! { munge -n | unmunge; } >/dev/null 2>&1; then
    nohup setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged -F \
      >"$logs/munged.out" 2>&1 </dev/null &
    echo $! >"$pids/munged.pid"
    retry 10 munged sh -c 'munge -n | unmunge'
  fi

  mem_mb=$(awk '/^MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
  # Facts for this kind of machine: proctrack/cgroup fails (no freezer cgroup) -> linuxproc + task/none;
  # MailProg=/bin/true silences a missing-mailer error; batch_sched_delay=0 removes a 3 s start delay;
  # kill_invalid_depend cancels jobs whose dependency can never be met; MinJobAge keeps finished jobs visible
  # to scontrol/squeue for an hour (sacct is disabled without slurmdbd).
  cat >/etc/slurm/slurm.conf <<CONF
ClusterName=shakerdeck
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
MailProg=/bin/true
SlurmctldPidFile=$spool/slurmctld.pid
SlurmdPidFile=$spool/slurmd.pid
StateSaveLocation=$spool/slurmctld
SlurmdSpoolDir=$spool/slurmd
SlurmctldLogFile=$logs/slurmctld.log
SlurmdLogFile=$logs/slurmd.log
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
DependencyParameters=kill_invalid_depend
MinJobAge=3600
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF

  # -D keeps each daemon in the foreground, so $! is the daemon's own pid
  nohup slurmctld -D >"$logs/slurmctld.out" 2>&1 </dev/null &
  echo $! >"$pids/slurmctld.pid"
  nohup slurmd -D -N "$host" >"$logs/slurmd.out" 2>&1 </dev/null &
  echo $! >"$pids/slurmd.pid"
fi

end=$((SECONDS + timeout))
state=
while [ $SECONDS -lt $end ]; do
  started_alive "$pids/slurmctld.pid" || fail "slurmctld exited: $(tail -n 3 "$logs/slurmctld.out" 2>/dev/null)"
  started_alive "$pids/slurmd.pid" || fail "slurmd exited: $(tail -n 3 "$logs/slurmd.out" 2>/dev/null)"
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
  if [ "$state" = idle ]; then
    echo "start-slurm: node $host idle"
    exit 0
  fi
  sleep 0.25
done
fail "node $host not idle after ${timeout}s (state '${state}'); logs in $logs"
