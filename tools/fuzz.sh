#!/usr/bin/env bash
# Fuzzes with libFuzzer + AddressSanitizer + UBSan (tests/fuzz/README.md):
#  - response (default): the response parser (engine/src/response.cpp) and the JSON parser under it
#    (json_lite.cpp), seeded with the real Affordance-R1 outputs;
#  - masks: the mask readers: mask images (PNG/JPEG/BMP/GIF through stb_image, image.h's rule), MAT-files
#    (matfile.cpp) and COCO RLE JSON / strings (dataset.cpp, rle.cpp), seeded by tests/fuzz/mask_seeds.py.
#
#   tools/fuzz.sh            # response parser, 30 seconds
#   tools/fuzz.sh 600        # response parser, 10 minutes
#   tools/fuzz.sh masks 20   # mask readers, 20 seconds
#   tools/fuzz.sh 60 -jobs=2 # extra arguments go to libFuzzer
#
# Needs clang++ (clang 14) with libFuzzer (Debian: clang-14, libclang-rt-14-dev or the llvm-14 runtime).
# Builds build/fuzz/fuzz_<target>; the growing corpus is build/fuzz/corpus (masks: build/fuzz/corpus_masks)
# and a crashing input is written as build/fuzz/crash-*. Exits 0 when no crash or invariant violation
# was found.
set -euo pipefail
cd "$(dirname "$0")/.."
target=response
if [[ "${1:-}" == "masks" || "${1:-}" == "response" ]]; then
  target="$1"
  shift
fi
seconds="${1:-30}"
shift || true

CXX="${CXX_FUZZ:-clang++}"
if ! command -v "$CXX" >/dev/null; then
  echo "fuzz.sh: $CXX not found; run tools/setup.sh (it installs clang) or set CXX_FUZZ" >&2
  exit 2
fi

out=build/fuzz
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -Iengine/include -Iengine/src -Ibuild/third_party_include)

if [[ "$target" == "masks" ]]; then
  mkdir -p "$out/corpus_masks"
  # The readers and what they call (dataset.cpp for rle_parse_json; stb_impl.cpp compiles stb_image).
  # One object per source, rebuilt when the source or an engine header is newer (stb_impl.cpp under
  # ASan takes minutes on a busy machine).
  mkdir -p "$out/obj"
  objs=()
  for src in engine/src/image.cpp engine/src/matfile.cpp engine/src/rle.cpp engine/src/dataset.cpp \
             engine/src/json_util.cpp engine/src/mask.cpp engine/src/geometry.cpp engine/src/status.cpp \
             engine/src/stb_impl.cpp engine/src/heatmap.cpp tests/fuzz/fuzz_masks.cpp; do
    obj="$out/obj/$(basename "${src%.cpp}").o"
    newest=$(ls -t "$src" engine/include/aff/*.h | head -1)
    [[ "$src" == *stb_impl.cpp ]] && newest="$src"
    extra=()
    # stb_image 2.27 calls memcpy(NULL, src, 0) for an empty first PNG IDAT chunk (legal PNG; harmless, but
    # UBSan's nonnull-attribute check reports it): that one check is off for stb's own code only.
    [[ "$src" == *stb_impl.cpp ]] && extra=(-fno-sanitize=nonnull-attribute)
    if [[ ! -f "$obj" || "$newest" -nt "$obj" || "$0" -nt "$obj" ]]; then
      "$CXX" "${flags[@]}" "${extra[@]}" -ffp-contract=off -c "$src" -o "$obj"
    fi
    objs+=("$obj")
  done
  "$CXX" -fsanitize=fuzzer,address,undefined "${objs[@]}" -o "$out/fuzz_masks"
  PY=/usr/bin/python3
  [[ -x "$PY" ]] || PY=python3
  "$PY" tests/fuzz/mask_seeds.py "$out/corpus_masks"
  ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}" \
    "$out/fuzz_masks" -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=4096 \
    -artifact_prefix="$out/" -print_final_stats=1 "$@" "$out/corpus_masks"
  exit $?
fi

mkdir -p "$out/corpus"
"$CXX" "${flags[@]}" \
  engine/src/response.cpp engine/src/json_lite.cpp tests/fuzz/fuzz_response.cpp \
  -o "$out/fuzz_response"
# Seeds: the six real outputs (copied, so libFuzzer's additions stay out of tests/fixtures).
cp tests/fixtures/affordance-r1-outputs/*.txt "$out/corpus/"

# Tokens that matter to the parsers.
cat > "$out/response.dict" <<'DICT'
"<think>"
"</think>"
"<rethink>"
"</rethink>"
"<answer>"
"</answer>"
"\"bbox_2d\": "
"\"point_2d\": "
"\"affordance\": "
"NaN"
"Infinity"
"-Infinity"
"true"
"false"
"null"
"\\u"
"\\ud800"
"\\udc00"
"1e400"
"9223372036854775808"
"\xc2\xa0"
"\xe3\x80\x80"
DICT

ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}" \
  "$out/fuzz_response" -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=4096 \
  -dict="$out/response.dict" -artifact_prefix="$out/" -print_final_stats=1 "$@" "$out/corpus"
