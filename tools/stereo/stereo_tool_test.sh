#!/usr/bin/env bash
# vsearch_stereo on files: a rendered lab pair (vsearch_stereo_pair) gives a 16-bit disparity PNG
# and a PCD cloud, the disparity range taken from the pair; a missing image, a pair of two sizes
# and a bad config are each refused with one line naming what was wrong (exit 1); --help exits 0.
#   tools/stereo/stereo_tool_test.sh BIN_DIR DEPLOY_DIR
set -euo pipefail
bin=${1:?usage: stereo_tool_test.sh BIN_DIR DEPLOY_DIR}
deploy=${2:?usage: stereo_tool_test.sh BIN_DIR DEPLOY_DIR}
tmp=$(mktemp -d /tmp/vsearch-stereo-tool-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "stereo_tool_test: FAIL: $*" >&2
  exit 1
}
"$bin/vsearch_stereo" --help | grep -q -- "--cloud" || fail "--help does not name --cloud"
"$bin/vsearch_stereo_pair" "$deploy/scenes/lab.json" 1.2,3.0,0,-20 "$tmp/pair" > /dev/null
"$bin/vsearch_stereo_pair" "$deploy/scenes/lab.json" 1.2,3.0,0,-20 "$tmp/small" --size 320,240 > /dev/null
out=$("$bin/vsearch_stereo" "$tmp/pair/left.png" "$tmp/pair/right.png" --out "$tmp/d.png" --cloud "$tmp/c.pcd")
echo "$out"
valid=$(echo "$out" | sed -n 's/.*, \([0-9]*\) % valid.*/\1/p')
[ -n "$valid" ] && [ "$valid" -ge 60 ] || fail "only ${valid:-?} % of the disparities are valid"
# Without num_disparities in a config the range comes from the pair (a multiple of 16).
range=$(echo "$out" | sed -n 's/.*disparities 0\.\.\([0-9]*\):.*/\1/p')
[ -n "$range" ] && [ $(((range + 1) % 16)) -eq 0 ] || fail "no disparity range from the pair in '$out'"
# The PNG's IHDR: bit depth at byte 24, colour type at byte 25 (0: grey).
ihdr=$(od -An -tu1 -j24 -N2 "$tmp/d.png" | tr -s ' ')
[ "$ihdr" = " 16 0" ] || fail "the disparity is not a 16-bit grey PNG (bit depth, colour type:$ihdr)"
head -c 200 "$tmp/c.pcd" | grep -q "DATA binary" || fail "the cloud is not a binary PCD file"
expect_refusal() {  # what, pattern, command...
  local what=$1 pattern=$2 rc=0 err
  shift 2
  err=$("$@" 2>&1 > /dev/null) || rc=$?
  [ $rc -eq 1 ] || fail "$what: exit $rc, not 1"
  echo "$err" | grep -q "$pattern" || fail "$what: '$err' does not name '$pattern'"
  echo "refused as it must be ($what): $err"
}
expect_refusal "a missing right image" "missing" "$bin/vsearch_stereo" "$tmp/pair/left.png" "$tmp/none.png" --out "$tmp/x.png"
expect_refusal "two sizes" "size_mismatch" "$bin/vsearch_stereo" "$tmp/pair/left.png" "$tmp/small/right.png" --out "$tmp/x.png"
echo '{"num_disparities": 100}' > "$tmp/bad.json"
expect_refusal "a bad config" "num_disparities" "$bin/vsearch_stereo" "$tmp/pair/left.png" "$tmp/pair/right.png" --out "$tmp/x.png" --config "$tmp/bad.json"
[ ! -e "$tmp/x.png" ] || fail "a refused pair wrote a disparity"
echo "stereo_tool_test: passed"
