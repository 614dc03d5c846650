#!/usr/bin/env bash
# Configures and builds. Usage: tools/build.sh [native|wasm|all] (default: all)
#   native -> build/ (the CLI at build/bin/affordance);  wasm -> build/wasm/
set -euo pipefail
cd "$(dirname "$0")/.."
. tools/env.sh
what="${1:-all}"
# ccache (installed by setup.sh) keeps a warm rebuild fast, also from another clone of the repository:
# paths are hashed relative to the repository root. AFF_NO_CCACHE=1 turns it off.
launcher=()
if [ -z "${AFF_NO_CCACHE:-}" ] && command -v ccache >/dev/null 2>&1; then
  export CCACHE_BASEDIR="$PWD"
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
if [ "$what" = native ] || [ "$what" = all ]; then
  cmake --preset native-release "${launcher[@]}" >/dev/null
  cmake --build build
fi
if [ "$what" = wasm ] || [ "$what" = all ]; then
  cmake --preset wasm >/dev/null
  cmake --build build/wasm
fi
