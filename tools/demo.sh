#!/usr/bin/env bash
# Installs what is missing, builds the native CLI, and evaluates the bundled sample's predictions.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh --native
. tools/env.sh
tools/build.sh native
echo
echo "\$ build/bin/affordance eval --data assets/sample --pred assets/sample/predictions.jsonl"
build/bin/affordance eval --data assets/sample --pred assets/sample/predictions.jsonl
