#!/usr/bin/env bash
# The live view (issue 16), with real processes on real DDS (domains 76, 77) and a client nobody
# here wrote: Foxglove's own @foxglove/ws-protocol client and OMG IDL decoder (tests/live/):
# 1. `vsearch search --live PORT` on the lab: the client connects during the mission, subscribes
#    to every channel, and decodes every message (CDR with the channel's omgidl schema, JSON);
#    every derived channel and the main recorded topics carry messages, none fails to decode,
#    and the progress it decoded (mission/progress and /vsearch/progress) is the report's;
#    a client that comes at view 3 gets the state so far (the progress from view 1, the map, ...);
# 2. meanwhile misbehaving clients (tests/live/bad_clients.mjs: garbage, a wrong subprotocol, a
#    frame cut mid-message, a request cut mid-header, a 100 KB message) are answered by status
#    messages, refused or closed, and counted in DIR/live.json;
# 3. the mission is unchanged by all this: the same views as the same search without --live.
#   tests/integration/live_test.sh BIN_DIR SCENES_DIR LIVE_DIR
set -uo pipefail
bin=${1:?usage: live_test.sh BIN_DIR SCENES_DIR LIVE_DIR}
scenes=${2:?usage: live_test.sh BIN_DIR SCENES_DIR LIVE_DIR}
live=${3:?usage: live_test.sh BIN_DIR SCENES_DIR LIVE_DIR}
tmp=$(mktemp -d /tmp/vsearch-live-XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  [ -n "${KEEP_TMP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "live_test: FAIL: $*" >&2
  for f in "$tmp"/*.log "$tmp"/with/logs/live.log; do [ -f "$f" ] && { echo "--- $f" >&2; tail -20 "$f" >&2; }; done
  exit 1
}
[ -d "$live/node_modules/@foxglove/ws-protocol" ] || fail "$live/node_modules has no @foxglove/ws-protocol (tools/setup.sh installs it: npm ci --prefix tests/live)"
command -v node > /dev/null || fail "no node (tools/setup.sh installs nodejs)"
port=$(python3 -c "import socket; s=socket.socket(); s.bind(('', 0)); print(s.getsockname()[1]); s.close()")
args=(search --scene "$scenes/lab.json" --seed 3 --views 10 --no-record)

# 1 and 2: the mission with its live view, the clients during it.
timeout 240 "$bin/vsearch" "${args[@]}" --domain 76 --live "$port" --out "$tmp/with" > "$tmp/with.log" 2>&1 &
mission=$!
pids+=("$mission")
for _ in $(seq 300); do
  grep -q "live view on" "$tmp/with/logs/live.log" 2>/dev/null && break
  sleep 0.2
done
grep -q "live view on" "$tmp/with/logs/live.log" 2>/dev/null || fail "the live view did not start"
(cd "$live" && timeout 200 node client.mjs "ws://127.0.0.1:$port" --out "$tmp/client.json" --until-final --seconds 180) \
  > "$tmp/client.log" 2>&1 &
client=$!
pids+=("$client")
for _ in $(seq 600); do
  grep -qE '^view +3/' "$tmp/with.log" && break
  sleep 0.2
done
# The bad clients, and a client that comes late: it gets the state so far (the latched messages).
(cd "$live" && timeout 30 node client.mjs "ws://127.0.0.1:$port" --out "$tmp/late.json" --seconds 10) > "$tmp/late.log" 2>&1 &
late=$!
(cd "$live" && timeout 60 node bad_clients.mjs 127.0.0.1 "$port" --out "$tmp/bad.json") > "$tmp/bad.log" 2>&1 ||
  fail "bad_clients.mjs: $(cat "$tmp/bad.log")"
wait "$late" || fail "the late client: $(cat "$tmp/late.log")"
wait "$mission"; rc=$?
[ "$rc" -eq 0 ] || fail "the mission with --live exited $rc"
wait "$client" || fail "the client: $(cat "$tmp/client.log")"

# 3. The same search without the live view.
timeout 240 "$bin/vsearch" "${args[@]}" --domain 77 --out "$tmp/without" > "$tmp/without.log" 2>&1 ||
  fail "the mission without --live exited $?"

python3 - "$tmp" <<'EOF' || fail "checks failed"
import json, sys
tmp = sys.argv[1]
client = json.load(open(f"{tmp}/client.json"))
bad = json.load(open(f"{tmp}/bad.json"))
stats = json.load(open(f"{tmp}/with/live.json"))
with_m = json.load(open(f"{tmp}/with/metrics.json"))
without_m = json.load(open(f"{tmp}/without/metrics.json"))
errors = []
def check(ok, what):
    if not ok: errors.append(what)

check(client["serverInfo"] and client["serverInfo"]["name"] == "vsearch", f"serverInfo {client['serverInfo']}")
check(client["why"] == "the mission's final progress", f"the client ended by: {client['why']}")
seen = client["seen"]
derived = ["/vsearch/robot", "/vsearch/camera", "/vsearch/path", "/vsearch/scene", "/vsearch/map", "/vsearch/map_image",
           "/vsearch/visibility", "/vsearch/visibility_image", "/vsearch/target_probability",
           "/vsearch/target_probability_image", "/vsearch/progress"]
recorded = ["robot/state", "sensor/cloud", "sensor/image", "map/grid2d", "map/delta", "vismap/candidates", "vismap/heat",
            "planner/next_view", "mission/progress", "map/target_probability", "map/target_belief", "rating/result",
            "recognizer/detections", "vsearch/status"]
channels = {c["topic"]: c for c in client["channels"]}
for t in derived:
    check(channels.get(t, {}).get("encoding") == "json" and channels[t]["schemaEncoding"] == "jsonschema", f"{t}: {channels.get(t)}")
for t in recorded:
    check(channels.get(t, {}).get("encoding") == "cdr" and channels[t]["schemaEncoding"] == "omgidl", f"{t}: {channels.get(t)}")
for t in derived + recorded:
    check(seen.get(t, {}).get("messages", 0) > 0, f"no message on {t}")
for t, e in seen.items():
    check(e["failures"] == 0, f"{t}: {e['failures']} of {e['messages']} did not decode: {e.get('first_error')}")
    check("schema_error" not in e, f"{t}: schema: {e.get('schema_error')}")
# The decoded progress is the report's (by view: the latched ones and a new one may cross).
report = [round(u, 9) for u in with_m["unknown_percent"]]
for t in ["mission/progress", "/vsearch/progress"]:
    running = [round(p["unknown_percent"], 9) for p in sorted(client["progress"][t], key=lambda p: p["view"])
               if p["state"] == "running"]
    check(running == report, f"{t}: decoded unknown % {running}, the report's {report}")
    check(any(p["state"] != "running" for p in client["progress"][t]), f"{t}: no final progress decoded")
# The late client: the progress from view 1, the map, the scene, the robot at once.
late = json.load(open(f"{tmp}/late.json"))
for t in ["mission/progress", "/vsearch/progress"]:
    views = sorted(p["view"] for p in late["progress"][t] if p["state"] == "running")
    check(views[:3] == [1, 2, 3], f"late client: {t} views {views}")
for t in ["/vsearch/map", "/vsearch/scene", "/vsearch/robot", "/vsearch/target_probability", "map/grid2d", "map/snapshot"]:
    check(late["seen"].get(t, {}).get("messages", 0) >= 1, f"late client: nothing on {t}")
for t, e in late["seen"].items():
    check(e["failures"] == 0, f"late client: {t}: {e['failures']} did not decode: {e.get('first_error')}")
# Grids and images: as many bytes as their size says.
sh = client["shapes"]
for t in ["/vsearch/map", "/vsearch/visibility", "/vsearch/target_probability"]:
    g = sh.get(t, {})
    check(g.get("data_bytes", 0) > 0 and g["data_bytes"] % (g["column_count"] * g["cell_stride"]) == 0, f"{t}: {g}")
for t in ["/vsearch/map_image", "/vsearch/visibility_image", "/vsearch/target_probability_image"]:
    g = sh.get(t, {})
    check(g.get("encoding") == "rgb8" and g.get("data_bytes") == g.get("width", 0) * g.get("height", -1) * 3, f"{t}: {g}")
check({"robot", "views", "next_view", "found"} <= set(sh.get("/vsearch/scene", {}).get("entity_ids", [])), f"scene: {sh.get('/vsearch/scene')}")

# The misbehaving clients: answered, refused, closed, counted.
g = bad["garbage"]
check(g.get("statuses_before_oversized") == 9 and all(s["level"] == 2 for s in g["statuses"]), f"garbage: {g}")
check(g.get("close_code") == 1009, f"the 100 KB message: close code {g.get('close_code')}")
check(bad["no_protocol"].get("opened") is False and bad["no_protocol"].get("error"), f"no protocol: {bad['no_protocol']}")
check(bad["cut_frame"].get("upgraded") is True, f"cut frame: {bad['cut_frame']}")
c = stats["counters"]
for k in ["rejected.bad_json", "rejected.no_op", "rejected.unsupported_op", "rejected.bad_subscription",
          "rejected.binary_message", "rejected.no_subprotocol", "rejected.oversized_message"]:
    check(c.get(k, 0) >= 1, f"live.json: {k} not counted: {c}")
check(c.get("connections", 0) >= 3, f"live.json connections: {c}")

# The mission: unchanged.
check(with_m["views"] == without_m["views"], f"views {with_m['views']} with --live, {without_m['views']} without")
check(with_m["view_configurations"] == without_m["view_configurations"], "the views differ with --live")
check(with_m["end_state"] == without_m["end_state"], f"end_state {with_m['end_state']} / {without_m['end_state']}")
for e in errors: print("  " + e)
counts = {t: e["messages"] for t, e in sorted(seen.items())}
print(f"live_test: {len(channels)} channels, messages per channel {counts}")
decoded = [round(p["unknown_percent"], 3) for p in sorted(client["progress"]["mission/progress"], key=lambda p: p["view"])
           if p["state"] == "running"]
print(f"live_test: unknown % per view decoded from mission/progress {decoded}, the report's {[round(u, 3) for u in report]}")
g = sh.get("/vsearch/map", {})
print(f"live_test: /vsearch/map {g.get('column_count')} columns x {g.get('data_bytes', 0) // max(1, g.get('column_count', 1))} rows")
print(f"live_test: decoded progress = the report's ({len(report)} views); bad clients counted {dict((k, v) for k, v in c.items() if k.startswith('rejected'))}")
sys.exit(1 if errors else 0)
EOF
echo "live_test: PASS"
