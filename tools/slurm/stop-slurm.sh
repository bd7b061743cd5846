#!/usr/bin/env bash
# stop-slurm.sh - cancel the test cluster's jobs, then stop exactly the daemons start-slurm.sh started,
# by the pids it recorded (same SLURM_LOCAL_DIR). Never touches a daemon it did not start.
set -uo pipefail

pids=${SLURM_LOCAL_DIR:-/tmp/shakerdeck-slurm}/pids

# is_daemon PID NAME: PID is a live, non-zombie process whose comm is NAME
is_daemon() {
  [ -r "/proc/$1/stat" ] && [ "$(cat "/proc/$1/comm" 2>/dev/null)" = "$2" ] \
    && ! awk '{exit ($3 == "Z") ? 0 : 1}' "/proc/$1/stat"
}

if [ -s "$pids/slurmctld.pid" ] && is_daemon "$(cat "$pids/slurmctld.pid")" slurmctld; then
  jobs=$(squeue -h -o %A 2>/dev/null | sort -u)
  if [ -n "$jobs" ]; then
    # shellcheck disable=SC2086
    scancel $jobs 2>/dev/null
    for _ in $(seq 40); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.25; done
  fi
fi

for daemon in slurmd slurmctld munged; do
  file=$pids/$daemon.pid
  [ -s "$file" ] || continue
  pid=$(cat "$file")
  if is_daemon "$pid" "$daemon"; then
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 60); do is_daemon "$pid" "$daemon" || break; sleep 0.25; done
    if is_daemon "$pid" "$daemon"; then
      echo "stop-slurm: $daemon ($pid) ignored TERM for 15 s; sending KILL"
      kill -KILL "$pid" 2>/dev/null
    fi
    echo "stop-slurm: stopped $daemon ($pid)"
  fi
  rm -f "$file"
done
