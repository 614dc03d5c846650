#!/usr/bin/env bash
# Installs what is missing, builds the native CLI, and runs the bundled sample end to end:
#   1. the recorded masks of assets/sample/predictions.jsonl, scored as they are;
#   2. the recorded responses (answers in 840x840 model space) -> `affordance segment` with GrabCut
#      (weight-free, OpenCV) -> masks -> `affordance eval`;
#   3. the data engine loop (`affordance engine`) on the recorded responses with the geometric judge.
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
echo
echo "== 3. the data engine loop: recorded responses -> GrabCut -> eval + reward -> the geometric judge -> a review queue"
echo "   (no network: no endpoint is configured, so infer replays the recorded responses and the judge is geometric@1)"
rm -rf build/demo/engine
cat > build/demo/engine.json <<JSON
{"format": "affordance-studio/engine", "version": 1, "work_dir": "engine",
 "infer": {"recorded": "$PWD/assets/sample/predictions.jsonl"},
 "segment": {"segmenter": "grabcut"}, "reward": {"profile": "reference"},
 "judge": {"policy": "accept=7,reject=3"}}
JSON
echo "\$ build/bin/affordance engine --data assets/sample --config build/demo/engine.json"
build/bin/affordance engine --data assets/sample --config build/demo/engine.json
echo
echo "== next: review the queue in the browser (build the studio with tools/build.sh wasm; decisions go into the"
echo "   dataset folder, so review a copy):"
echo "   cp -r assets/sample build/demo/review-sample"
echo "   build/bin/affordance review --data build/demo/review-sample --pred build/demo/engine/queue.jsonl"
