#!/usr/bin/env bash
# The decision with 1, 2, 4 and 8 rating workers (issue 17): build/bench/vsearch_bench's
# BM_Decision with the workers as processes on this host, then on other hosts (Linux network
# namespaces, tools/lib/netns_hosts.sh: the services and the benchmark on host a, the workers
# alternately on hosts b and c, DDS multicast discovery over a bridge; needs CAP_NET_ADMIN), and
# what a host of CORES cores would give, modelled from the one-worker run's measured split: the
# time before the first job (candidates, the planner's examination) and after the last one are
# fixed, the 20 jobs of 50 candidates cost what one worker spent per job, W workers take
# ceil(20 / W) rounds, and W is at most CORES - 2 (the services keep two cores).
#   tools/experiments/decision_scaling.sh OUT [CORES]   (OUT/processes.json, OUT/hosts.json, OUT/table.md)
set -euo pipefail
out=${1:?usage: decision_scaling.sh OUT [CORES]}
cores=${2:-16}
root=$(cd "$(dirname "$0")/../.." && pwd)
bin="$root/build/bin"
bench="$root/build/bench/vsearch_bench"
. "$root/tools/lib/netns_hosts.sh"
mkdir -p "$out"
[ -x "$bench" ] || { echo "decision_scaling: $bench missing (tools/run.sh test builds it)" >&2; exit 1; }

echo "decision_scaling: workers as processes on this host"
"$bench" --benchmark_filter='BM_Decision/' --benchmark_format=json > "$out/processes.json"

tag=vsd$$
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2> /dev/null || true; done
  netns_hosts_remove "$tag" 3
}
trap cleanup EXIT
netns_hosts_make "$tag" 3 || { echo "decision_scaling: cannot make network namespaces (run as root)" >&2; exit 1; }
# BM_Decision/W runs on domain 61, 62, 78, 79 for W = 1, 2, 4, 8 (tests/bench/decision_benchmarks.cpp).
for w_dom in 1:61 2:62 4:78 8:79; do
  w=${w_dom%%:*} dom=${w_dom##*:}
  for ((k = 0; k < w; k++)); do
    host=$([ $((k % 2)) -eq 0 ] && echo b || echo c)
    ip netns exec "${tag}${host}" "$bin/rating_worker" --id "w$k" --domain "$dom" > "$out/worker-$w-$k.log" 2>&1 &
    pids+=($!)
    disown
  done
done
echo "decision_scaling: workers on hosts b and c"
ip netns exec "${tag}a" env VSEARCH_BENCH_EXTERNAL_WORKERS=1 "$bench" --benchmark_filter='BM_Decision/' \
  --benchmark_format=json > "$out/hosts.json"

python3 - "$out" "$cores" << 'PY'
import json, math, sys
out, cores = sys.argv[1], int(sys.argv[2])
def rows(name):
    d = json.load(open(f"{out}/{name}.json"))
    return {int(b["workers"]): b for b in d["benchmarks"] if "workers" in b}
proc, hosts = rows("processes"), rows("hosts")
lines = ["| workers | processes: decision ms | to candidates | to first result | rating | hosts: decision ms | to candidates | to first result | rating |",
         "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
for w in sorted(proc):
    p, h = proc[w], hosts.get(w, {})
    f = lambda b, k: f"{b[k]:.0f}" if k in b else "-"
    lines.append(f"| {w} | {f(p, 'mean_ms')} | {f(p, 'to_candidates_ms')} | {f(p, 'to_first_result_ms')} | {f(p, 'rating_ms')} | "
                 f"{f(h, 'mean_ms')} | {f(h, 'to_candidates_ms')} | {f(h, 'to_first_result_ms')} | {f(h, 'rating_ms')} |")
one = proc[1]
jobs = 20
per_job = (one["to_first_result_ms"] + one["rating_ms"]) / jobs  # one worker rates every job in turn
fixed = one["to_candidates_ms"] + one["to_next_view_ms"]
lines += ["", f"Model for a host of {cores} cores (from the one-worker run: {per_job:.1f} ms a job of 50 candidates, "
          f"{fixed:.0f} ms before the first job and after the last; W <= {cores - 2}):", "",
          "| workers | modelled decision ms |", "| --- | --- |"]
for w in [1, 2, 4, 8, cores - 2]:
    if w > cores - 2: continue
    lines.append(f"| {w} | {fixed + math.ceil(jobs / w) * per_job:.0f} |")
open(f"{out}/table.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
