#!/usr/bin/env bash
# Installs what is missing, builds native and wasm, and runs every test:
# the engine's unit tests natively and as wasm under node, the CLI integration tests, and the
# native-vs-wasm comparison. Prints a closing "N passed, N failed" line.
#   tools/test.sh --asan   instead: the asan preset (AddressSanitizer + UBSan, build/asan) and the whole
#                          native suite under it, with tools/sanitizers/ (CONTRIBUTING.md "Sanitizers");
#                          the wasm build is made too, since native suites load its bundle.
set -euo pipefail
cd "$(dirname "$0")/.."
asan=0
if [ "${1:-}" = --asan ]; then asan=1; fi
start=$(date +%s)
tools/setup.sh
. tools/env.sh
if [ "$asan" = 1 ]; then
  tools/build.sh wasm
  cmake --preset asan >/dev/null
  cmake --build build/asan
  echo "== asan build done at $(( $(date +%s) - start )) s"
else
  tools/build.sh all
fi

failed=0
passed_total=0; failed_total=0
run_ctest() {  # run_ctest NAME DIR
  echo "== $1 tests (ctest)"
  local log="$2/ctest.log"
  set +e
  ctest --test-dir "$2" --output-on-failure -j"$(nproc)" 2>&1 | tee "$log"
  local rc=${PIPESTATUS[0]}
  set -e
  [ "$rc" = 0 ] || failed=1
  local line f t
  line=$(grep -E 'tests passed, [0-9]+ tests failed out of [0-9]+' "$log" | tail -1 || true)
  if [ -z "$line" ]; then failed=1; echo "no ctest summary for $1"; return; fi
  f=$(echo "$line" | sed -E 's/.* ([0-9]+) tests failed out of ([0-9]+).*/\1/')
  t=$(echo "$line" | sed -E 's/.* ([0-9]+) tests failed out of ([0-9]+).*/\2/')
  passed_total=$((passed_total + t - f)); failed_total=$((failed_total + f))
}
if [ "$asan" = 1 ]; then
  run_ctest asan build/asan
  echo "== done in $(( $(date +%s) - start )) s"
  echo "all: ${passed_total} passed, ${failed_total} failed"
  exit $failed
fi
run_ctest native build
run_ctest wasm build/wasm

# A short libFuzzer run of the response parser (tools/fuzz.sh; longer runs: tools/fuzz.sh 600).
echo "== fuzz (response parser, 20 s)"
if tools/fuzz.sh 20 > build/fuzz.log 2>&1; then
  passed_total=$((passed_total + 1)); tail -2 build/fuzz.log
else
  failed=1; failed_total=$((failed_total + 1)); tail -30 build/fuzz.log
fi
# The mask readers (PNG/JPEG/BMP/GIF, MAT-files, COCO RLE JSON): tools/fuzz.sh masks, 20 s of fuzzing
# (plus about a minute to build the ASan objects the first time).
echo "== fuzz (mask readers, 20 s)"
if tools/fuzz.sh masks 20 > build/fuzz_masks.log 2>&1; then
  passed_total=$((passed_total + 1)); tail -2 build/fuzz_masks.log
else
  failed=1; failed_total=$((failed_total + 1)); tail -30 build/fuzz_masks.log
fi

echo "== done in $(( $(date +%s) - start )) s"
echo "all: ${passed_total} passed, ${failed_total} failed"
exit $failed
