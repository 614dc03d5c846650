#!/usr/bin/env bash
# Installs what Affordance Studio needs on Debian 12, idempotently: only missing packages are
# installed (apt), nothing is downloaded from anywhere else. Safe to run again and again.
#   tools/setup.sh            # everything (native + wasm + test tools)
#   tools/setup.sh --native   # only what the native CLI needs (tools/demo.sh uses this)
set -euo pipefail

want_wasm=1
for a in "$@"; do
  case "$a" in
    --native) want_wasm=0 ;;
    *) echo "setup.sh: unknown option $a" >&2; exit 2 ;;
  esac
done

# Native build: compiler, CMake, Ninja, header-only libraries, CLI11.
pkgs=(g++ cmake ninja-build pkg-config nlohmann-json3-dev libstb-dev libcli11-dev)
# Benchmark baseline (numpy) and test helpers (Debian's python3 for generators and the baseline).
pkgs+=(python3 python3-numpy)
# The reward: the Python module (pybind11), WordNet data for the default profile's similarity,
# gensim to check our word2vec cosine against, clang for the libFuzzer target.
pkgs+=(pybind11-dev python3-dev wordnet-base python3-gensim clang)
if [ "$want_wasm" = 1 ]; then
  # WebAssembly build and its test runner.
  pkgs+=(emscripten nodejs)
fi

missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup.sh: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup.sh: all ${#pkgs[@]} packages present"
fi
