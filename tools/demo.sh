#!/usr/bin/env bash
# Installs what is missing, builds the native CLI, and runs the bundled sample end to end:
#   1. the recorded masks of assets/sample/predictions.jsonl, scored as they are;
#   2. the recorded responses (answers in 840x840 model space) -> `affordance segment` with GrabCut
#      (weight-free, OpenCV) -> masks -> `affordance eval`.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh --native
. tools/env.sh
tools/build.sh native
echo
echo "== 1. the recorded masks (simulated SAM output, as recorded in predictions.jsonl)"
echo "\$ build/bin/affordance eval --data assets/sample --pred assets/sample/predictions.jsonl"
build/bin/affordance eval --data assets/sample --pred assets/sample/predictions.jsonl
echo
echo "== 2. the recorded responses, segmented with GrabCut"
mkdir -p build/demo
echo "\$ build/bin/affordance segment --data assets/sample --pred assets/sample/predictions.jsonl --segmenter grabcut --out build/demo/segmented.jsonl"
build/bin/affordance segment --data assets/sample --pred assets/sample/predictions.jsonl --segmenter grabcut \
  --out build/demo/segmented.jsonl
echo "\$ build/bin/affordance eval --data assets/sample --pred build/demo/segmented.jsonl"
build/bin/affordance eval --data assets/sample --pred build/demo/segmented.jsonl
