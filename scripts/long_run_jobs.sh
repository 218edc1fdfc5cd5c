# Sourced by the resumable long-run scripts (train_robot_models.sh, ablate_sim_to_real.sh,
# mount_transfer.sh): their commands run niced, each with its pid in $RUN/, so that a stop reaches
# them. Background commands of a non-interactive shell start with SIGINT ignored, so a stop sends
# SIGTERM: padepth train / train-pose then checkpoint and exit 143, synth and eval stop (their outputs
# are written to temporary names, so nothing half-done looks finished).
# The sourcing script sets DRY (1: print commands, run nothing), NICE, RUN and LOGS, and defines
# say MESSAGE; jobs_trap_stop installs the handler, after which STOP=1 means a stop was requested.

# The log file of a command: LOGS/NAME.log; /dev/null in dry runs, whose plan goes to fd 3 (the
# script's own stdout). Reopening /dev/stdout instead would give a second file offset when stdout is
# a file (`--dry-run > plan.txt`), and the two writers would overwrite each other's lines.
logfile() { if [ "$DRY" = 1 ]; then echo /dev/null; else echo "$LOGS/$1.log"; fi; }
if [ "$DRY" = 1 ]; then exec 3>&1; fi

# argv...: printed in dry runs, run niced otherwise; its pid in RUN/ while it runs. The job subshells
# ignore INT and TERM (so that they outlive a stop and record how their command ended); the command
# gets the default dispositions back, or a stop during its start-up, before it installs its own
# handlers, would be lost.
run() {
  if [ "$DRY" = 1 ]; then printf '    %s\n' "$(printf '%q ' "$@")" >&3; return 0; fi
  local pid rc=0
  ( trap - INT TERM; exec nice -n "$NICE" "$@" ) &
  pid=$!
  echo "$pid" > "$RUN/$pid.pid"
  wait "$pid" || rc=$?
  rm -f "$RUN/$pid.pid"
  return "$rc"
}

STOP=0
jobs_on_signal() {
  STOP=1
  say "stop requested: checkpointing the running trainings"
  touch "$RUN/stop"   # for jobs that wait on another job rather than run a command
  local f
  for f in "$RUN"/*.pid; do
    [ -e "$f" ] || continue
    kill -TERM "$(basename "$f" .pid)" 2>/dev/null || true
  done
}
jobs_trap_stop() { rm -f "$RUN/stop"; trap jobs_on_signal INT TERM; }

# A work folder remembers the configuration it was made with: jobs_check_config WORK NAME FLAG writes
# config_text (defined by the sourcing script) to WORK/config.txt, or, when the folder holds another
# one, prints both and exits 2 (a resumed run must not mix two configurations).
jobs_check_config() {
  if [ -f "$1/config.txt" ]; then
    if ! diff "$1/config.txt" <(config_text) > /dev/null; then
      echo "$2: $1 was made with another configuration:" >&2
      diff "$1/config.txt" <(config_text) >&2 || true
      echo "use another $3 folder (or delete this one)" >&2
      exit 2
    fi
  else
    config_text > "$1/config.txt"
  fi
}
