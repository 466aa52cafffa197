#!/usr/bin/env bash
# Several hosts on one machine: an exploration mission with its services spread over three Linux
# network namespaces joined by a bridge (veth pairs, 10.77.0.0/24, DDS multicast discovery as on
# a LAN): host A runs the launcher, every service and rating worker w1; hosts B and C each run one
# rating worker (w3, w4), the launcher waiting for them with --remote-workers 2. Mid-mission the
# test cuts B's link. Asserts that no decision is lost (the mission makes every view of its budget,
# no decision fails) and that the planner declares w3 vanished; prints the time from the cut to
# that, and the jobs re-issued. The namespaces are made and removed here (needs CAP_NET_ADMIN).
#   tests/integration/multihost_test.sh BIN_DIR
set -euo pipefail
bin=${1:?usage: multihost_test.sh BIN_DIR}
. "$(dirname "$0")/../../tools/lib/netns_hosts.sh"
views=12
domain=72
tag=vs$$
A=${tag}a B=${tag}b C=${tag}c
tmp=$(mktemp -d /tmp/vsearch-multihost-XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2> /dev/null || true; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -KILL "$p" 2> /dev/null || true; done
  netns_hosts_remove "$tag" 3
  [ -n "${KEEP_TMP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "multihost_test: FAIL: $*" >&2
  for f in "$tmp"/launcher.log "$tmp"/out/logs/planner.log; do [ -f "$f" ] && { echo "--- $f" >&2; tail -20 "$f" >&2; }; done
  exit 1
}

netns_hosts_make "$tag" 3 || fail "cannot make network namespaces (ip netns add needs CAP_NET_ADMIN: run as root)"

# Small rating jobs, so that every decision spreads over the three workers.
echo '{"batch_size": 4}' > "$tmp/planner.json"
ip netns exec "$B" "$bin/rating_worker" --id w3 --domain $domain > "$tmp/w3.log" 2>&1 &
pids+=($!)
ip netns exec "$C" "$bin/rating_worker" --id w4 --domain $domain > "$tmp/w4.log" 2>&1 &
pids+=($!)
ip netns exec "$A" "$bin/vsearch" explore --views $views --workers 1 --remote-workers 2 --domain $domain \
  --no-observable --no-record --planner-config "$tmp/planner.json" --out "$tmp/out" > "$tmp/launcher.log" 2>&1 &
launcher=$!
pids+=($launcher)

# Cut B's link once the mission is under way (its third view).
for _ in $(seq 1 1200); do
  grep -q "^view   3/" "$tmp/launcher.log" 2> /dev/null && break
  kill -0 $launcher 2> /dev/null || fail "the launcher ended before its third view"
  sleep 0.05
done
grep -q "^view   3/" "$tmp/launcher.log" || fail "no third view within 60 s"
cut_at=$(date +%s.%N)
ip -n "$A" link set "${tag}b" down
echo "multihost_test: cut host B's link after view 3 at $(date -d @"$cut_at" +%H:%M:%S.%3N)"

rc=0
wait $launcher || rc=$?
[ $rc -eq 0 ] || fail "the launcher exited $rc"
m="$tmp/out/metrics.json"
python3 - "$m" "$tmp/out/logs/planner.log" "$cut_at" $views << 'PY' || fail "the mission's figures are not what they must be"
import datetime, json, re, sys
metrics, planner_log, cut_at, views = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
m = json.load(open(metrics))
c = m["planner"]["counters"]
ok = True
def check(cond, what):
    global ok
    print(("ok   " if cond else "FAIL ") + what)
    ok &= cond
check(m["views"] == views, f"the mission made {m['views']} of its {views} views")
check(m["end_state"] == "done", f"end: {m['end_state']} ({m['end_reason']})")
check(c.get("decisions.failed", 0) == 0, f"decisions failed: {c.get('decisions.failed', 0)}")
check(c.get("workers.joined", 0) >= 3, f"workers joined: {c.get('workers.joined', 0)} (w1 on A, w3 on B, w4 on C)")
check(c.get("workers.vanished", 0) >= 1, f"workers vanished: {c.get('workers.vanished', 0)}")
detect = None
day = datetime.datetime.fromtimestamp(cut_at).date()
for line in open(planner_log):
    if "worker w3 vanished" in line:
        t = datetime.datetime.combine(day, datetime.time.fromisoformat(line.split()[0])).timestamp()
        if t >= cut_at - 1:
            detect = t - cut_at
            break
check(detect is not None, "the planner logged w3 vanished after the cut")
if detect is not None:
    print(f"figures: w3 declared vanished {detect * 1000:.0f} ms after the cut; "
          f"jobs sent {c.get('jobs.sent', 0)}, re-issued {c.get('jobs.reissued', 0)}, "
          f"decisions made {c.get('decisions.made', 0)}, mission wall {m['mission_wall_s']:.1f} s")
sys.exit(0 if ok else 1)
PY
echo "multihost_test: passed"
