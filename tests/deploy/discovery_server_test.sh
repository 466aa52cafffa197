#!/usr/bin/env bash
# Test of the discovery-server deployment (deploy/README.md), without Docker: every participant a
# Fast DDS discovery CLIENT (deploy/qos/vsearch_discovery_client.xml) of a fast-discovery-server on
# 127.0.0.1 at a free port; a 3-view exploration must run, and with the server gone it must not.
# Usage: tests/deploy/discovery_server_test.sh [BIN_DIR]   (default: <repo>/build/bin)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BIN=$(cd "${1:-$ROOT/build/bin}" && pwd)
DOMAIN=56
SERVER_EXE=${FAST_DISCOVERY_SERVER:-/usr/bin/fast-discovery-server}

fail() { echo "discovery_server_test: FAIL: $*" >&2; exit 1; }
for exe in "$BIN/vsearch" "$BIN/sim_plant" "$BIN/map_server" "$BIN/visibility_map" "$BIN/planner" \
           "$BIN/hrp2_gateway" "$BIN/rating_worker"; do
  [ -x "$exe" ] || fail "$exe not built"
done
[ -x "$SERVER_EXE" ] || fail "$SERVER_EXE missing (Debian package fastdds-tools: run tools/setup.sh)"
command -v ss >/dev/null || fail "ss missing (iproute2: run tools/setup.sh)"

TMP=$(mktemp -d "${TMPDIR:-/tmp}/vsearch_ds_test.XXXXXX")
SERVER_PID=""
LAUNCHER_PID=""
# Stops the launcher (its services get SIGKILL from PR_SET_PDEATHSIG when it dies; they are also
# killed here by id, in case) and the server; removes the tmpdir.
stop_launcher() {
  [ -n "$LAUNCHER_PID" ] || return 0
  local kids
  kids=$(pgrep -P "$LAUNCHER_PID" || true)
  kill -TERM "$LAUNCHER_PID" 2>/dev/null || true
  for _ in $(seq 50); do kill -0 "$LAUNCHER_PID" 2>/dev/null || break; sleep 0.1; done
  kill -KILL "$LAUNCHER_PID" 2>/dev/null || true
  wait "$LAUNCHER_PID" 2>/dev/null || true
  for k in $kids; do kill -KILL "$k" 2>/dev/null || true; done
  LAUNCHER_PID=""
}
stop_server() {
  [ -n "$SERVER_PID" ] || return 0
  kill -TERM "$SERVER_PID" 2>/dev/null || true
  for _ in $(seq 50); do kill -0 "$SERVER_PID" 2>/dev/null || break; sleep 0.1; done
  kill -KILL "$SERVER_PID" 2>/dev/null || true
  wait "$SERVER_PID" 2>/dev/null || true
  SERVER_PID=""
}
cleanup() {
  stop_launcher
  stop_server
  rm -rf "$TMP"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }'; }

# The server: a free UDP port of its own, outside the DDS domains' ports (7400 + 250 d, d < 100)
# and the ephemeral range (32768-60999).
PORT=""
for _ in $(seq 20); do
  p=$((61000 + RANDOM % 4000))
  [ -z "$(ss -Hlun "sport = :$p")" ] || continue
  "$SERVER_EXE" -i 0 -l 127.0.0.1 -p "$p" >"$TMP/server.log" 2>&1 &
  SERVER_PID=$!
  for _ in $(seq 50); do
    grep -q "Server is running" "$TMP/server.log" && break
    kill -0 "$SERVER_PID" 2>/dev/null || break
    sleep 0.1
  done
  if grep -q "Server is running" "$TMP/server.log" && kill -0 "$SERVER_PID" 2>/dev/null; then
    PORT=$p
    break
  fi
  stop_server
done
[ -n "$PORT" ] || { cat "$TMP/server.log" >&2 || true; fail "could not start $SERVER_EXE on 127.0.0.1"; }
echo "discovery server (pid $SERVER_PID) on 127.0.0.1:$PORT"

# The client profiles with this server's port (Fast DDS 2.9 XML has no variables).
sed "s#<port>11811</port>#<port>$PORT</port>#g" "$ROOT/deploy/qos/vsearch_discovery_client.xml" >"$TMP/client.xml"
grep -q "<address>127.0.0.1</address><port>$PORT</port>" "$TMP/client.xml" ||
  fail "no 127.0.0.1:11811 server locator in deploy/qos/vsearch_discovery_client.xml"
export VSEARCH_QOS_PROFILES="$ROOT/deploy/qos/vsearch_profiles.xml:$TMP/client.xml"
export VSEARCH_PARTICIPANT_PROFILE=vsearch_discovery_client
unset ROS_DISCOVERY_SERVER FASTDDS_ENVIRONMENT_FILE VSEARCH_DOMAIN_ID

# Runs the launcher in the background (so that the trap can stop it); rc in LAUNCH_RC.
launch() {
  local log=$1
  shift
  "$BIN/vsearch" explore --views 3 --workers 2 --no-observable --domain "$DOMAIN" "$@" >"$log" 2>&1 &
  LAUNCHER_PID=$!
  LAUNCH_RC=0
  wait "$LAUNCHER_PID" || LAUNCH_RC=$?
  LAUNCHER_PID=""
}

# 1. Through the server: the mission makes its 3 views.
t0=$(now)
launch "$TMP/with_server.log" --out "$TMP/explore" --timeout 60
t_with=$(elapsed "$t0")
if [ "$LAUNCH_RC" -ne 0 ]; then
  tail -n 40 "$TMP/with_server.log" >&2
  for f in "$TMP"/explore/logs/*.log; do [ -f "$f" ] && { echo "--- $f" >&2; tail -n 10 "$f" >&2; }; done
  fail "vsearch explore through the discovery server exited $LAUNCH_RC"
fi
cat "$TMP/with_server.log"
[ -f "$TMP/explore/metrics.json" ] || fail "no $TMP/explore/metrics.json"
python3 - "$TMP/explore/metrics.json" <<'EOF' || fail "metrics.json: not the 3-view mission"
import json, sys
m = json.load(open(sys.argv[1]))
print(f"metrics: views {m.get('views')}, end_state {m.get('end_state')!r} ({m.get('end_reason')}), "
      f"wall {m.get('wall_s', -1):.2f} s, workers {m.get('workers')}")
sys.exit(0 if m.get("views") == 3 and m.get("end_state") == "done" else 1)
EOF
# Discovery: from the launcher's participant to the last service reported running.
first=$(grep -m1 -o '^[0-9:.]* vsearch INFO DDS domain' "$TMP/with_server.log" | cut -d' ' -f1 || true)
last=$(grep 'is running$' "$TMP/with_server.log" | tail -n1 | cut -d' ' -f1 || true)
if [ -n "$first" ] && [ -n "$last" ]; then
  awk -v a="$first" -v b="$last" 'function s(t, p) { split(t, p, ":"); return p[1] * 3600 + p[2] * 60 + p[3] }
    BEGIN { printf "services discovered through the server in %.2f s\n", s(b) - s(a) }'
fi
echo "mission through the discovery server: $t_with s (launcher wall time)"

# 2. The same launcher without the server: clients find nobody, it must fail within --timeout 5.
stop_server
t0=$(now)
launch "$TMP/without_server.log" --out "$TMP/explore_no_server" --timeout 5
t_without=$(elapsed "$t0")
tail -n 5 "$TMP/without_server.log"
[ "$LAUNCH_RC" -ne 0 ] || fail "vsearch explore ran without the discovery server: discovery did not go through it"
grep -q "did not come up\|did not report\|did not match" "$TMP/without_server.log" ||
  fail "without the server the launcher failed (rc $LAUNCH_RC), but not for want of its services"
[ ! -f "$TMP/explore_no_server/metrics.json" ] || fail "a mission report without the discovery server"
awk -v t="$t_without" 'BEGIN { exit !(t < 60) }' || fail "without the server the launcher took $t_without s to give up"
echo "without the server: exit $LAUNCH_RC after $t_without s (services not found)"
echo "discovery_server_test: PASS"
