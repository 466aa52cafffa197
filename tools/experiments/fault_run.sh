#!/usr/bin/env bash
# One mission with faults: runs `vsearch MODE` on a private --domain and, when the progress line
# of view AT appears, kill -9's each named service (its process group, by the --domain in its
# arguments); prints the mission's report line. Usage:
#   tools/experiments/fault_run.sh OUT MODE AT "service[,service...]" [vsearch options...]
#   e.g. tools/experiments/fault_run.sh /tmp/f explore 10 map_server --views 40
# KILL_REPEAT=n kills the services n times (at view AT, AT+2, ...). VSEARCH_BIN as in search_table.sh.
set -u
out=$1; mode=$2; at=$3; victims=$4; shift 4
bin=${VSEARCH_BIN:-$(cd "$(dirname "$0")/../.." && pwd)/build/bin/vsearch}
domain=${DOMAIN:-$((75 + RANDOM % 25))}
repeat=${KILL_REPEAT:-1}
mkdir -p "$out"
"$bin" "$mode" --out "$out" --domain "$domain" "$@" > "$out/stdout.log" 2> "$out/stderr.log" &
launcher=$!
kills=0
next=$at
while kill -0 "$launcher" 2>/dev/null; do
  if [ "$kills" -lt "$repeat" ] && grep -qE "^view +$next/" "$out/stdout.log" 2>/dev/null; then
    IFS=',' read -ra names <<< "$victims"
    for name in "${names[@]}"; do
      exe=${name%%-*}
      # the executable's path starts the command line (a path argument may hold its name too)
      if [ "$name" = recorder ]; then pid=$(pgrep -f "^[^ ]*/vsearch record .*--domain $domain\$" | head -1)
      elif [ "$name" = "$exe" ]; then pid=$(pgrep -f "^[^ ]*/$exe .*--domain $domain\$" | head -1)
      else pid=$(pgrep -f "^[^ ]*/$exe --id ${name#*-} .*--domain $domain\$" | head -1); fi
      if [ -n "$pid" ]; then kill -9 -- "-$pid" 2>/dev/null || kill -9 "$pid"; echo "killed $name (pid $pid) at view $next" >> "$out/kills.log"
      else echo "no process for $name at view $next" >> "$out/kills.log"; fi
    done
    kills=$((kills + 1)); next=$((next + 2))
  fi
  sleep 0.1
done
wait "$launcher"; rc=$?
echo "rc=$rc"; cat "$out/kills.log" 2>/dev/null; tail -3 "$out/stdout.log"
