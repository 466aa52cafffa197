#!/usr/bin/env bash
# The paper's exploration table (§IV-A): 50 views of the default lab scene for each motion cost
# weight lambda_MC in {0.01, 0.1, 0.2, 0.5, 2, 3} with lambda_NI = 1000; prints the total distance
# walked and the unknown share left beside the paper's row.
#
#   tools/experiments/lambda_mc.sh [OUT_DIR] [VIEWS]      (default out/lambda_mc, 50)
#
# Each run is a whole `vsearch explore` (every service a process); the voxels observable from the
# reachable area are computed once, by the first run, and given to the others. Build first
# (tools/setup.sh). Takes a few minutes.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-out/lambda_mc}
views=${2:-50}
bin=${VSEARCH_BIN:-build/bin/vsearch}   # a copy of build/bin keeps a long run safe from rebuilds
[ -x "$bin" ] || { echo "build first: tools/setup.sh" >&2; exit 2; }
mkdir -p "$out"
lambdas=(0.01 0.1 0.2 0.5 2 3)
paper_distance=(91.3 71.4 56.3 45.7 21 16)
paper_unknown=(13.8 13.7 13.7 16 21 19)
mask=""
field() {  # field FILE KEY: a number at the top level of metrics.json
  grep -o "\"$2\": [-0-9.e+]*" "$1" | head -1 | sed 's/.*: //'
}
for l in "${lambdas[@]}"; do
  dir="$out/$l"
  args=(explore --views "$views" --lambda-mc "$l" --lambda-ni 1000 --out "$dir")
  [ -n "$mask" ] && args+=(--observable "$mask")
  echo "== lambda_MC = $l -> $dir" >&2
  "$bin" "${args[@]}" > "$dir.log" 2>&1 || { echo "run failed, see $dir.log" >&2; tail -5 "$dir.log" >&2; exit 1; }
  if [ -z "$mask" ] && [ -f "$dir/state/observable.bt" ]; then
    cp "$dir/state/observable.bt" "$out/observable.bt"
    mask="$out/observable.bt"
  fi
done
printf '\n%-22s' "lambda_MC"; for l in "${lambdas[@]}"; do printf '%8s' "$l"; done; echo
printf '%-22s' "distance (m), paper"; for d in "${paper_distance[@]}"; do printf '%8s' "$d"; done; echo
printf '%-22s' "distance (m), ours"
for l in "${lambdas[@]}"; do printf '%8.1f' "$(field "$out/$l/metrics.json" distance_m)"; done; echo
printf '%-22s' "unknown (%), paper"; for u in "${paper_unknown[@]}"; do printf '%8s' "$u"; done; echo
printf '%-22s' "unknown (%), ours"
for l in "${lambdas[@]}"; do printf '%8.1f' "$(field "$out/$l/metrics.json" final_unknown_percent)"; done; echo
printf '%-22s' "observable unknown (%)"
for l in "${lambdas[@]}"; do printf '%8.1f' "$(field "$out/$l/metrics.json" final_observable_unknown_percent)"; done; echo
printf '%-22s' "views"
for l in "${lambdas[@]}"; do printf '%8s' "$(field "$out/$l/metrics.json" views)"; done; echo
printf '%-22s' "collisions"
for l in "${lambdas[@]}"; do printf '%8s' "$(field "$out/$l/metrics.json" collisions)"; done; echo
printf '%-22s' "wall (s)"
for l in "${lambdas[@]}"; do printf '%8.1f' "$(field "$out/$l/metrics.json" wall_s)"; done; echo
