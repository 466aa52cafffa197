#!/usr/bin/env bash
# The README's two commands:
#   tools/run.sh main [vsearch search options]       set up, build, run the main job (a search
#                                                     mission, report in out/search)
#   tools/run.sh test                                 set up, build, run the whole test suite
# Each installs what is missing (apt) and builds build/ first (tools/setup.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-}
shift || true
case "$what" in
  main)
    tools/setup.sh
    exec build/bin/vsearch search --out "${VSEARCH_OUT:-out/search}" "$@"
    ;;
  test)
    tools/setup.sh
    tools/fuzz/run.sh --build   # the libFuzzer targets (clang) that fuzz_bounded runs
    status=0
    ctest --test-dir build -L 'unit|component|integration' --output-on-failure -j 2 --timeout 300 || status=$?
    exit $status
    ;;
  *)
    echo "usage: tools/run.sh main|test" >&2
    exit 2
    ;;
esac
