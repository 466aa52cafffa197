#!/usr/bin/env bash
# Secure missions, measured: N times a 3-view `vsearch explore --secure` (every service
# authenticated with tools/security/make_pki.sh's material, discovery and data encrypted) while an
# unsecured `vsearch record` listens on the same domain. Prints, per run, whether the mission made
# its views and what the stranger recorded (it must hold nothing but its own status), then the
# success rate. Fast DDS 2.9.1 sometimes never matches an endpoint pair between two authenticated
# participants (a service "did not match" a topic, or a mission stalls): this measures how often.
#   tools/experiments/secure_missions.sh [N] [OUT_DIR]     (default 10, out/secure_missions)
set -euo pipefail
cd "$(dirname "$0")/../.."
n=${1:-10}
out=${2:-out/secure_missions}
bin=${VSEARCH_BIN:-build/bin}
domain=${VSEARCH_EXPERIMENT_DOMAIN:-78}
py=/usr/bin/python3
[ -x "$py" ] || py=python3
rm -rf "$out"
mkdir -p "$out"
tools/security/make_pki.sh "$out/pki" > /dev/null
ok=0
for i in $(seq 1 "$n"); do
  run="$out/$i"
  mkdir -p "$run"
  "$bin/vsearch" record --domain "$domain" --name stranger --out "$run/stranger.mcap" > "$run/stranger.log" 2>&1 &
  stranger=$!
  sleep 1
  start=$(date +%s%N)
  rc=0
  timeout 300 "$bin/vsearch" explore --secure "$out/pki" --views 3 --workers 2 --no-observable --domain "$domain" \
    --timeout 30 --out "$run/explore" > "$run/explore.log" 2>&1 || rc=$?
  wall_ms=$(( ($(date +%s%N) - start) / 1000000 ))
  kill -TERM $stranger
  wait $stranger || true
  verdict=$("$py" - "$run" "$rc" << 'PY'
import json, subprocess, sys
run, rc = sys.argv[1], int(sys.argv[2])
views = -1
try:
    views = json.load(open(f"{run}/explore/metrics.json"))["views"]
except Exception:
    pass
info = json.loads(subprocess.run(["build/bin/vsearch", "replay", f"{run}/stranger.mcap", "--info"],
                                 capture_output=True, text=True).stdout or "{}")
heard = {c["topic"]: c["messages"] for c in info.get("channels", []) if c["messages"]}
stranger_ok = set(heard) <= {"vsearch/status"}
print(f"{'ok' if rc == 0 and views == 3 else 'FAILED'} views={views} rc={rc} "
      f"stranger_heard={heard} stranger_{'ok' if stranger_ok else 'LEAK'}")
PY
)
  [[ "$verdict" == ok* ]] && ok=$((ok + 1))
  reason=$(grep -m1 -o "ERROR.*" "$run/explore.log" | cut -c1-100 || true)
  printf 'run %2d: %s, %d ms %s\n' "$i" "$verdict" "$wall_ms" "${reason:+($reason)}"
done
echo "secure missions: $ok of $n made their 3 views"
