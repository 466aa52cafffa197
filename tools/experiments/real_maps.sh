#!/usr/bin/env bash
# Real maps (issue 15): 50-view explorations and a search on the real office map fr_079.bt and on
# its hard variants (build/bin/vsearch_maps: moved down 0.5 m, tilted 1 degree, 400 stray voxels
# below the floor, a floor uneven by +-0.3 m in independent 2 m tiles and in smooth patches, the
# region where the original's start is chosen (read from its exploration) emptied within 2 m), and on a
# 200 x 200 x 20 m synthetic outdoor map at 0.2 m explored in a 30 x 30 m --bounds. Writes
# DIR/maps/*.bt, DIR/<map>-{explore,search}/ and DIR/table.md.
#   tools/experiments/real_maps.sh [DIR] [VIEWS] [SEED]
set -euo pipefail
cd "$(dirname "$0")/../.."
dir=${1:-out/real_maps}
views=${2:-50}
seed=${3:-1}
bin=build/bin
real=${VSEARCH_DATA_DIR:-../shared/data}/maps/fr_079.bt
mkdir -p "$dir/maps"
make_variant() {  # name, options...
  local name=$1
  shift
  [ -f "$dir/maps/$name.bt" ] || "$bin/vsearch_maps" variant "$real" "$dir/maps/$name.bt" "$@" > /dev/null
}
make_variant down --shift-z -0.5
make_variant tilt --tilt-deg 1
make_variant stray --stray 400
make_variant uneven_tiles --uneven 0.3
make_variant uneven_smooth --uneven 0.3 --smooth
[ -f "$dir/maps/outdoor.bt" ] || "$bin/vsearch_maps" outdoor "$dir/maps/outdoor.bt" > /dev/null

row() {  # map label, scene, mission, extra options...
  local label=$1 scene=$2 mission=$3
  shift 3
  local out=$dir/$label-$mission
  local t0 rc
  t0=$(date +%s.%N)
  rc=0
  "$bin/vsearch" "$mission" --scene "$scene" --views "$views" --out "$out" --no-record "$@" > "$out.log" 2>&1 || rc=$?
  python3 - "$out/metrics.json" "$label" "$mission" "$rc" "$(date +%s.%N)" "$t0" << 'EOF' >> "$dir/table.md"
import json, sys
path, label, mission, rc, t1, t0 = sys.argv[1:]
try:
    m = json.load(open(path))
except Exception as e:
    print(f"| {label} | {mission} | exit {rc}: no report ({e}) |" + " |" * 8)
    sys.exit(0)
s = m.get("start", {})
obs = m["observable_unknown_percent"]
unk = m["unknown_percent"]
found = "" if mission == "explore" else ("found at view %s" % m.get("views_to_detection") if m.get("found") else "not found")
print(f"| {label} | {mission} | ({s.get('x', 0):.2f}, {s.get('y', 0):.2f}) floor {s.get('floor_z', 0):.2f} m "
      f"{'chosen' if s.get('chosen') else 'given'} | {m['views']} | "
      f"{unk[0]:.1f} → {unk[-1]:.1f} | {obs[0]:.1f} → {obs[-1]:.1f} | {m['collisions']} | "
      f"{m['end_state']} ({rc}) {found} | {(m.get('observable') or {}).get('seconds', 0):.1f} | {float(t1) - float(t0):.0f} |")
EOF
}
{
  echo "| map | mission | start | views | unknown % (first → last) | observable unknown % | collisions | end (exit) | observable s | wall s |"
  echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
} > "$dir/table.md"
for m in fr_079 down tilt stray uneven_tiles uneven_smooth empty_start; do
  scene=$dir/maps/$m.bt
  [ "$m" = fr_079 ] && scene=$real
  if [ "$m" = empty_start ]; then  # where the original's start was chosen, emptied
    at=$(python3 -c "import json, sys; s = json.load(open(sys.argv[1]))['start']; print('%s,%s' % (s['x'], s['y']))" \
      "$dir/fr_079-explore/metrics.json")
    make_variant empty_start --empty-region "$at,2.0"
  fi
  row "$m" "$scene" explore
  row "$m" "$scene" search --seed "$seed"
done
row outdoor "$dir/maps/outdoor.bt" explore --bounds -15,-15,15,15
row outdoor "$dir/maps/outdoor.bt" search --bounds -15,-15,15,15 --seed "$seed"
cat "$dir/table.md"
