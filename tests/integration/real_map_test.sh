#!/usr/bin/env bash
# Any real OctoMap as the world (issue 15), with real processes on real DDS (domain 75):
# 1. a variant of the real office map fr_079.bt moved down by 0.5 m with 200 stray voxels below
#    its floor (build/bin/vsearch_maps): `vsearch explore` chooses a start on the floor at about
#    -0.55 m, takes its views, unknown falls, no collision;
# 2. a synthetic outdoor map (0.2 m voxels, buildings, trees) explored in a 30 x 30 m --bounds:
#    the robot's map at 0.2 m, the report's bounds those given, no collision;
# 3. refusals before any service starts, each with one clear line and a non-zero exit: a --start
#    inside a table of the lab, a map with no floor, one with no room for the body, one whose
#    bounds no grid holds (the message suggests --bounds).
#   tests/integration/real_map_test.sh BIN_DIR DATA_DIR SCENES_DIR
set -uo pipefail
bin=${1:?usage: real_map_test.sh BIN_DIR DATA_DIR SCENES_DIR}
data=${2:?usage: real_map_test.sh BIN_DIR DATA_DIR SCENES_DIR}
scenes=${3:?usage: real_map_test.sh BIN_DIR DATA_DIR SCENES_DIR}
tmp=$(mktemp -d /tmp/vsearch-realmap-XXXXXX)
cleanup() { [ -n "${KEEP_TMP:-}" ] || rm -rf "$tmp"; }
trap cleanup EXIT
fail() {
  echo "real_map_test: FAIL: $*" >&2
  for f in "$tmp"/*.log; do [ -f "$f" ] && { echo "--- $f" >&2; tail -15 "$f" >&2; }; done
  exit 1
}
metric() { python3 -c "import json,sys; m=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$1" "$2"; }

"$bin/vsearch_maps" variant "$data/maps/fr_079.bt" "$tmp/down.bt" --shift-z -0.5 --stray 200 > "$tmp/maps.log" 2>&1 ||
  fail "vsearch_maps variant"
"$bin/vsearch_maps" outdoor "$tmp/outdoor.bt" --size 60,60,12 --buildings 6 --trees 20 >> "$tmp/maps.log" 2>&1 ||
  fail "vsearch_maps outdoor"
for kind in no-floor no-free huge; do
  "$bin/vsearch_maps" bad "$kind" "$tmp/$kind.bt" >> "$tmp/maps.log" 2>&1 || fail "vsearch_maps bad $kind"
done

# 1. The real map moved down, with strays below its floor.
timeout 240 "$bin/vsearch" explore --scene "$tmp/down.bt" --views 6 --domain 75 --out "$tmp/down" --no-record \
  > "$tmp/down.log" 2>&1 || fail "explore of the moved-down map: exit code $?"
m=$tmp/down/metrics.json
[ "$(metric "$m" "m['end_state']")" = done ] || fail "down: end_state $(metric "$m" "m['end_state']")"
[ "$(metric "$m" "m['views'] >= 3")" = True ] || fail "down: $(metric "$m" "m['views']") views"
[ "$(metric "$m" "m['collisions']")" = 0 ] || fail "down: $(metric "$m" "m['collisions']") collisions"
[ "$(metric "$m" "m['start']['chosen']")" = True ] || fail "down: the start was not chosen"
[ "$(metric "$m" "-0.75 < m['start']['floor_z'] < -0.45")" = True ] ||
  fail "down: the start's floor at $(metric "$m" "m['start']['floor_z']") m, not about -0.55"
[ "$(metric "$m" "m['observable_unknown_percent'][-1] < m['observable_unknown_percent'][0] - 1")" = True ] ||
  fail "down: the observable unknown did not fall: $(metric "$m" "m['observable_unknown_percent']")"
echo "down: $(metric "$m" "m['views']") views, start $(metric "$m" "m['start']"), unknown $(metric "$m" "m['observable_unknown_percent']")"

# 2. The outdoor map in a region.
timeout 240 "$bin/vsearch" explore --scene "$tmp/outdoor.bt" --bounds -15,-15,15,15 --views 6 --domain 75 \
  --out "$tmp/outdoor" --no-record > "$tmp/outdoor.log" 2>&1 || fail "explore of the outdoor map: exit code $?"
m=$tmp/outdoor/metrics.json
[ "$(metric "$m" "m['end_state']")" = done ] || fail "outdoor: end_state $(metric "$m" "m['end_state']")"
[ "$(metric "$m" "m['map_resolution']")" = 0.2 ] || fail "outdoor: map resolution $(metric "$m" "m['map_resolution']")"
[ "$(metric "$m" "m['bounds']['min'][:2] == [-15, -15] and m['bounds']['max'][:2] == [15, 15]")" = True ] ||
  fail "outdoor: bounds $(metric "$m" "m['bounds']")"
[ "$(metric "$m" "m['collisions']")" = 0 ] || fail "outdoor: $(metric "$m" "m['collisions']") collisions"
[ "$(metric "$m" "m['unknown_percent'][-1] < m['unknown_percent'][0]")" = True ] || fail "outdoor: unknown did not fall"
echo "outdoor: $(metric "$m" "m['views']") views, start $(metric "$m" "m['start']"), unknown $(metric "$m" "m['unknown_percent']")"

# 3. Refused before any service starts: exit code not 0, one line naming the problem, no service log.
refused() {  # name, expected text, vsearch arguments...
  local name=$1 want=$2
  shift 2
  timeout 120 "$bin/vsearch" explore --views 3 --domain 75 --out "$tmp/$name" --no-record "$@" > "$tmp/$name.log" 2>&1
  local rc=$?
  [ "$rc" -ne 0 ] || fail "$name: exit code 0"
  [ "$rc" -ne 124 ] || fail "$name: hung (killed after 120 s)"
  grep -q -- "$want" "$tmp/$name.log" || fail "$name: no line with '$want'"
  [ ! -e "$tmp/$name/logs/sim_plant.log" ] || fail "$name: services were started"
  echo "$name: exit $rc: $(grep -- "$want" "$tmp/$name.log" | head -1)"
}
refused start_in_table "in contact with 'table_south_1" --scene "$scenes/lab.json" --start 3.0,0.6,0
refused no_floor "no floor in the map" --scene "$tmp/no-floor.bt"
refused no_free "no place where the robot's body" --scene "$tmp/no-free.bt"
refused huge "(--bounds)" --scene "$tmp/huge.bt"
echo "real_map_test: PASS"
