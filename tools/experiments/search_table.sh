#!/usr/bin/env bash
# The search experiment (issue 6): seeded target placements in several scenes, each searched by
# our strategy (visibility map, DP and NI with the wide / deep switch) and, in the same harness
# with the same seeds, by three baselines: random candidate choice, nearest frontier first (as
# explore_lite does) and NI with Imax only (optimistic, as nbvplanner). Every run is a whole
# `vsearch search` (every service a process) with a view budget. Two reference rows: the oracle
# (knows the true position, walks to the nearest view of it) and exploration only (ours, lambda_dp 0
# in the wide search). Prints per scene and strategy
# the success rate within the budget, and the median views and distance to detection (found
# runs), and writes them to OUT/table.md.
#
#   tools/experiments/search_table.sh [OUT_DIR] [SEEDS] [VIEWS]    (default out/search_table, 20, 50)
#
# SCENES and STRATEGIES (space-separated) override the defaults from the environment, and
# SEARCH_ARGS adds options to every `vsearch search` (e.g. "--elevation 35,62");
# SEED_START and SEED_STEP (0, 1) split the seeds over parallel invocations (two on 2 cores:
# SEED_START=0 SEED_STEP=2 and SEED_START=1 SEED_STEP=2), the last one prints the table. Runs go
# seed by seed, so a partial run covers every scene and strategy; a run whose metrics.json exists
# is not run again (delete OUT_DIR to start over). Build first (tools/setup.sh). Takes about an
# hour for the defaults on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-out/search_table}
seeds=${2:-20}
views=${3:-50}
bin=${VSEARCH_BIN:-build/bin/vsearch}   # a copy of build/bin keeps a long run safe from rebuilds
[ -x "$bin" ] || { echo "build first: tools/setup.sh" >&2; exit 2; }
scenes=(${SCENES:-lab small_room office})
strategies=(${STRATEGIES:-visibility random nearest_frontier imax oracle explore})
mkdir -p "$out"
field() {  # field FILE KEY: a scalar at the top level of metrics.json
  grep -o "\"$2\": [^,}]*" "$1" | head -1 | sed 's/.*: //; s/"//g'
}
for ((seed = ${SEED_START:-0}; seed < seeds; seed += ${SEED_STEP:-1})); do
  for scene in "${scenes[@]}"; do
    for strategy in "${strategies[@]}"; do
      dir="$out/$scene/$strategy/$seed"
      [ -f "$dir/metrics.json" ] && continue
      mkdir -p "$dir"
      if ! "$bin" search --scene "deploy/scenes/$scene.json" --seed "$seed" --strategy "$strategy" --views "$views" \
          --workers 1 --no-observable --no-record ${SEARCH_ARGS:-} --out "$dir" > "$dir.log" 2>&1; then
        echo "run failed: $dir (see $dir.log)" >&2
        continue
      fi
      echo "$scene $strategy seed $seed: found $(field "$dir/metrics.json" found) in $(field "$dir/metrics.json" views) views" >&2
    done
  done
done
median() { sort -n | awk '{v[NR] = $1} END {if (NR == 0) print "-"; else if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
{
  echo "| scene | strategy | runs | found within $views views | success | median views to detection | median distance to detection (m) | median position error (m) | collisions (missions with one) |"
  echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
  for scene in "${scenes[@]}"; do
    for strategy in "${strategies[@]}"; do
      runs=0 found=0 contacts=0 touched=0
      : > "$out/.views" ; : > "$out/.dist" ; : > "$out/.err"
      for m in "$out/$scene/$strategy"/*/metrics.json; do
        [ -f "$m" ] || continue
        runs=$((runs + 1))
        c=$(field "$m" collisions)
        contacts=$((contacts + ${c:-0}))
        [ "${c:-0}" -gt 0 ] && touched=$((touched + 1))
        if [ "$(field "$m" found)" = "true" ]; then
          found=$((found + 1))
          field "$m" views_to_detection >> "$out/.views"
          field "$m" distance_to_detection_m >> "$out/.dist"
          field "$m" position_error_m >> "$out/.err"
        fi
      done
      rate=$(awk -v f=$found -v r=$runs 'BEGIN {if (r) printf "%.0f %%", 100 * f / r; else print "-"}')
      printf "| %s | %s | %d | %d | %s | %s | %s | %s | %d (%d) |\n" "$scene" "$strategy" $runs $found "$rate" \
        "$(median < "$out/.views")" "$(median < "$out/.dist" | awk '{printf "%s", ($1 == "-" ? "-" : sprintf("%.1f", $1))}')" \
        "$(median < "$out/.err" | awk '{printf "%s", ($1 == "-" ? "-" : sprintf("%.3f", $1))}')" $contacts $touched
    done
  done
} | tee "$out/table.md"
rm -f "$out/.views" "$out/.dist" "$out/.err"
