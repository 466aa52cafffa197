#!/usr/bin/env bash
# The mission survives (issue 14), with real processes on real DDS:
# 1. `vsearch explore` of the lab, 16 views, with five services kill -9'd one after the
#    other as the views go by (planner, map_server, hrp2_gateway, sim_plant, visibility_map) and
#    then two at once (planner + map_server): the launcher restarts each, each rejoins, and the
#    mission ends as an unkilled one does: "done", the whole budget, every view number reported
#    once, and metrics.json lists the seven restarts.
# 2. SIGINT to the launcher mid-mission: exit code 130, the report written with end_state
#    "interrupted", and the recording finished (`vsearch replay --info` reads it whole).
# 3. The recorder kill -9'd mid-mission: its file is not whole, and `vsearch replay --info` still
#    reads it up to its last complete chunk ("recovered").
# 4. A lossy network: every participant over Fast DDS's test UDP transport dropping 10 % of the
#    DATA messages (--drop-percent 10): the mission makes its whole budget.
#   tests/integration/survival_test.sh BIN_DIR SCENES_DIR
set -uo pipefail
bin=${1:?usage: survival_test.sh BIN_DIR SCENES_DIR}
scenes=${2:?usage: survival_test.sh BIN_DIR SCENES_DIR}
tmp=$(mktemp -d /tmp/vsearch-survival-XXXXXX)
launcher=
cleanup() {
  [ -n "$launcher" ] && kill -TERM "$launcher" 2> /dev/null
  [ -n "${KEEP_TMP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "survival_test: FAIL: $*" >&2
  for f in "$tmp"/*/stdout.log "$tmp"/*/stderr.log; do [ -f "$f" ] && { echo "--- $f" >&2; tail -15 "$f" >&2; }; done
  exit 1
}
# kill -9 of a service of the mission on domain $1 by its name ($2: an executable, or "recorder")
kill_service() {
  local pattern="^[^ ]*/$2 .*--domain $1\$"  # the executable starts the command line
  [ "$2" = recorder ] && pattern="^[^ ]*/vsearch record .*--domain $1\$"
  local pid
  pid=$(pgrep -f "$pattern" | head -1)
  [ -n "$pid" ] || fail "no process for $2 on domain $1"
  kill -9 -- "-$pid" 2> /dev/null || kill -9 "$pid"
  echo "killed $2 (pid $pid)"
}
views_seen() { grep -cE '^view +[0-9]+/' "$1" 2> /dev/null || true; }
wait_view() {  # log n: until n view lines are there (or the launcher is gone)
  while [ "$(views_seen "$1")" -lt "$2" ] && kill -0 "$launcher" 2> /dev/null; do sleep 0.05; done
}
metric() { python3 -c "import json,sys; m=json.load(open(sys.argv[1])); print($1)" "$2/metrics.json"; }

# 1. Kills.
out=$tmp/kills
mkdir -p "$out"
"$bin/vsearch" explore --scene "$scenes/lab.json" --views 16 --domain 73 --no-observable --out "$out" \
  > "$out/stdout.log" 2> "$out/stderr.log" &
launcher=$!
n=2
for victim in planner map_server hrp2_gateway sim_plant visibility_map planner+map_server; do
  wait_view "$out/stdout.log" "$n"
  kill -0 "$launcher" 2> /dev/null || fail "the launcher ended before view $n"
  for v in ${victim//+/ }; do kill_service 73 "$v"; done
  n=$((n + 2))
done
wait "$launcher"; rc=$?; launcher=
[ "$rc" -eq 0 ] || fail "the killed mission exited $rc"
[ "$(metric 'm["end_state"]' "$out")" = done ] || fail "end_state $(metric 'm["end_state"]' "$out")"
[ "$(metric 'm["views"]' "$out")" -eq 16 ] || fail "$(metric 'm["views"]' "$out") views of 16"
nums=$(grep -E '^view +[0-9]+/' "$out/stdout.log" | sed -E 's/^view +([0-9]+)\/.*/\1/' | tr '\n' ' ')
[ "$nums" = "$(seq -s ' ' 1 16) " ] || fail "the views reported were: $nums"
restarts=$(metric 'len([r for r in m["restarts"] if r.get("running_s") is not None])' "$out")
[ "$restarts" -eq 7 ] || fail "$restarts restarts that ran again, 7 expected: $(metric 'm["restarts"]' "$out")"
echo "kills: done, 16 views once each, 7 restarts; unknown $(metric 'm["final_unknown_percent"]' "$out") %, $(metric 'm["mission_wall_s"]' "$out") s"

# 2. Ctrl-C.
out=$tmp/interrupted
mkdir -p "$out"
"$bin/vsearch" explore --scene "$scenes/lab.json" --views 40 --domain 74 --no-observable --realtime --out "$out" \
  > "$out/stdout.log" 2> "$out/stderr.log" &
launcher=$!
wait_view "$out/stdout.log" 4
kill -INT "$launcher"
wait "$launcher"; rc=$?; launcher=
[ "$rc" -eq 130 ] || fail "SIGINT: exit code $rc, 130 expected"
[ "$(metric 'm["end_state"]' "$out")" = interrupted ] || fail "SIGINT: end_state $(metric 'm["end_state"]' "$out")"
"$bin/vsearch" replay "$out/mission.mcap" --info > "$out/info.json" 2> "$out/replay.log" || fail "the interrupted mission's recording does not read: $(cat "$out/replay.log")"
python3 -c "import json,sys; i=json.load(open(sys.argv[1])); assert i['recovered'] is None and i['messages'] > 0, i" "$out/info.json" \
  || fail "the interrupted mission's recording is not whole"
echo "SIGINT: exit 130, end_state interrupted after $(metric 'm["views"]' "$out") views, the recording whole"

# 3. The recorder killed.
out=$tmp/recorder
mkdir -p "$out"
"$bin/vsearch" explore --scene "$scenes/lab.json" --views 12 --domain 74 --no-observable --out "$out" \
  > "$out/stdout.log" 2> "$out/stderr.log" &
launcher=$!
wait_view "$out/stdout.log" 6
kill_service 74 recorder
wait "$launcher"; rc=$?; launcher=
[ "$rc" -eq 0 ] || fail "the mission without its recorder exited $rc"
"$bin/vsearch" replay "$out/mission.mcap" --info > "$out/info.json" 2> "$out/replay.log" || fail "the killed recorder's file does not read: $(cat "$out/replay.log")"
python3 -c "import json,sys; i=json.load(open(sys.argv[1])); assert i['recovered'] is not None and i['messages'] > 0, i" "$out/info.json" \
  || fail "the killed recorder's file was not recovered"
echo "recorder killed: its file replays from $(python3 -c "import json,sys; i=json.load(open(sys.argv[1])); print(i['messages'], 'messages of', i['recovered']['bytes'], 'bytes')" "$out/info.json")"

# 4. A lossy network.
out=$tmp/lossy
mkdir -p "$out"
"$bin/vsearch" explore --scene "$scenes/small_room.json" --views 8 --domain 73 --no-observable --drop-percent 10 \
  --out "$out" > "$out/stdout.log" 2> "$out/stderr.log"
rc=$?
[ "$rc" -eq 0 ] || fail "the lossy mission exited $rc"
[ "$(metric 'm["views"]' "$out")" -eq 8 ] || fail "the lossy mission made $(metric 'm["views"]' "$out") views of 8"
[ "$(metric 'm["drop_percent"]' "$out")" -eq 10 ] || fail "the report does not say the network dropped 10 %"
echo "10 % of DATA dropped: 8 views of 8 in $(metric 'm["mission_wall_s"]' "$out") s"
