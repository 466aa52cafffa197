#!/usr/bin/env bash
# Fuzzing (issue 14): builds the libFuzzer targets of tests/fuzz with clang-14 (ASan + UBSan +
# -fsanitize=fuzzer) in build-fuzz/ and runs each for SECONDS (default 60) on a copy of its seed
# corpus (new inputs go to build-fuzz/corpus/<target>, never into the repo). Prints per target
# the executions and the corpus size, and exits 1 if any target found a crash (its input is left
# in build-fuzz/crashes/<target>/: reproduce with build-fuzz/bin/<target> FILE, fix, and keep the
# input in tests/fuzz/corpus/<target>/ so the suite replays it).
#   tools/fuzz/run.sh [SECONDS] [TARGET...]     e.g. tools/fuzz/run.sh 600 fuzz_mcap
#   tools/fuzz/run.sh --build                   only build them (tools/run.sh test does, before the suite)
# The suite runs it for 5 s per target (the test fuzz_bounded).
set -uo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-60}
shift || true
build_only=
[ "$seconds" = --build ] && build_only=1
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_idl fuzz_map_file fuzz_mcap fuzz_json)
command -v clang++-14 > /dev/null || { echo "fuzz: clang++-14 is needed (apt-get install clang-14)" >&2; exit 2; }
mkdir -p build-fuzz
if [ ! -f build-fuzz/build.ninja ]; then
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 \
    -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_CXX_COMPILER_LAUNCHER="$(command -v ccache || true)" \
    -DVSEARCH_FUZZ=ON -DVSEARCH_SANITIZE=ON -DVSEARCH_BUILD_TESTS=OFF -DVSEARCH_BUILD_BENCH=OFF > build-fuzz/build.log 2>&1 \
    || { echo "fuzz: cmake failed, see build-fuzz/build.log" >&2; exit 2; }
fi
ninja -C build-fuzz "${targets[@]}" >> build-fuzz/build.log 2>&1 || { echo "fuzz: the build failed, see build-fuzz/build.log" >&2; tail -20 build-fuzz/build.log >&2; exit 2; }
[ -n "$build_only" ] && { echo "fuzz targets built in build-fuzz/bin"; exit 0; }
status=0
for t in "${targets[@]}"; do
  work=build-fuzz/corpus/$t crashes=build-fuzz/crashes/$t
  mkdir -p "$work" "$crashes"
  log=build-fuzz/$t.log
  # -rss_limit_mb / -malloc_limit_mb: an input that makes a loader allocate gigabytes is a finding
  ASAN_OPTIONS=detect_leaks=0 build-fuzz/bin/$t -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -malloc_limit_mb=1024 -print_final_stats=1 -artifact_prefix="$crashes/" "$work" "tests/fuzz/corpus/$t" > "$log" 2>&1
  rc=$?
  runs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' | tail -1)
  found=$(ls "$crashes" | wc -l)
  echo "$t: ${runs:-?} executions in $seconds s, corpus $(ls "$work" | wc -l) inputs, $found crash inputs (exit $rc)"
  if [ "$rc" -ne 0 ] || [ "$found" -gt 0 ]; then
    status=1
    grep -E "ERROR|SUMMARY|==[0-9]+==" "$log" | head -5 >&2
  fi
done
exit $status
