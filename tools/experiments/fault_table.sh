#!/usr/bin/env bash
# The fault table (issue 14): a mission run unkilled, then once per service with that service
# kill -9'd (its process group) when the progress line of view AT appears, then two services at
# once and one service three times in a row (views AT, AT+2, AT+4). Each run is a whole
# `vsearch MODE` (tools/experiments/fault_run.sh). Prints one row per run: how the mission
# ended, its views, whether every view number came once, the final observable unknown % and its
# difference to the unkilled run, found (search), each restart with how long the service was
# down (death to its first "running" status) and the mission's wall time against the unkilled
# run's (what the faults cost), and writes the rows to OUT/table.md.
#
#   tools/experiments/fault_table.sh OUT MODE AT [vsearch options...]
#   e.g. tools/experiments/fault_table.sh out/faults/explore explore 10 --views 40
#        tools/experiments/fault_table.sh out/faults/search search 10 --views 50 --seed 3
#
# VICTIMS overrides the list of single kills (default: every service of MODE). A run whose
# metrics.json exists is not run again. VSEARCH_BIN as in search_table.sh.
set -u
cd "$(dirname "$0")/../.."
out=$1; mode=$2; at=$3; shift 3
here=tools/experiments
default="map_server visibility_map planner hrp2_gateway rating_worker-w1 sim_plant"
[ "$mode" = search ] && default="$default recognizer"
victims=(${VICTIMS:-$default})
mkdir -p "$out"

run() {  # name victims repeat
  local dir=$out/$1
  [ -f "$dir/metrics.json" ] && return
  rm -rf "$dir"
  if [ "$2" = none ]; then
    mkdir -p "$dir"
    "${VSEARCH_BIN:-build/bin/vsearch}" "$mode" --out "$dir" --domain $((75 + RANDOM % 25)) "${extra[@]}" > "$dir/stdout.log" 2> "$dir/stderr.log"
  else
    KILL_REPEAT=$3 "$here/fault_run.sh" "$dir" "$mode" "$at" "$2" "${extra[@]}" > /dev/null 2>&1
  fi
}
extra=("$@")
run none none 1
for v in "${victims[@]}"; do run "$v" "$v" 1; done
run map_server+planner map_server,planner 1
run planner_x3 planner 3
run hrp2_gateway+sim_plant hrp2_gateway,sim_plant 1

python3 - "$out" "$mode" "$at" <<'EOF'
import json, os, re, sys, datetime
out, mode, at = sys.argv[1], sys.argv[2], int(sys.argv[3])
def load(name):
    d = os.path.join(out, name)
    try:
        m = json.load(open(os.path.join(d, 'metrics.json')))
    except Exception:
        return None
    lines = [l for l in open(os.path.join(d, 'stdout.log')) if re.match(r'^view +\d+/', l)]
    nums = [int(re.match(r'^view +(\d+)/', l).group(1)) for l in lines]
    m['_once'] = nums == list(range(1, len(nums) + 1))
    return m
base = load('none')
rows = []
names = ['none'] + sorted(n for n in os.listdir(out) if n != 'none' and os.path.isdir(os.path.join(out, n)))
hdr = '| run | end_state | views | each view once | observable unknown % | vs unkilled | found | restarts (service: down s) | mission wall s |'
rows.append(hdr)
rows.append('|' + ' --- |' * 9)
for n in names:
    m = load(n)
    if m is None:
        rows.append(f'| {n} | (no report) | | | | | | | |')
        continue
    ou = m.get('final_observable_unknown_percent', -1)
    diff = '' if base is None or n == 'none' else f"{ou - base.get('final_observable_unknown_percent', 0):+.2f}"
    rs = ', '.join(f"{r['service']}@{r.get('view')}: {((r.get('running_s') or 0) - r.get('died_s', 0)):.2f}"
                   for r in m.get('restarts', []))
    found = m.get('found', '') if mode == 'search' else ''
    if mode == 'search' and m.get('found'):
        found = f"yes ({m.get('views')} views, error {m.get('position_error_m', 0):.3f} m)"
    rows.append(f"| {n} | {m['end_state']} | {m['views']} | {'yes' if m['_once'] else 'NO'} | {ou:.2f} | {diff} | {found} | {rs} | {m.get('mission_wall_s', 0):.1f} |")
text = '\n'.join(rows)
print(text)
open(os.path.join(out, 'table.md'), 'w').write(f"{mode}, kills at view {at}, {datetime.date.today()}\n\n{text}\n")
EOF
