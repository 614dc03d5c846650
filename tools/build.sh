#!/usr/bin/env bash
# Configures and builds. Usage: tools/build.sh [native|wasm|all] (default: all)
#   native -> build/ (the CLI at build/bin/affordance);  wasm -> build/wasm/
set -euo pipefail
cd "$(dirname "$0")/.."
. tools/env.sh
what="${1:-all}"
if [ "$what" = native ] || [ "$what" = all ]; then
  cmake --preset native-release >/dev/null
  cmake --build build
fi
if [ "$what" = wasm ] || [ "$what" = all ]; then
  cmake --preset wasm >/dev/null
  cmake --build build/wasm
fi
