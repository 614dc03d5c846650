# Sourced by the tools/*.sh scripts: the environment Debian's emscripten 3.1.6 needs
# (ref: docs/reference/toolchain.md).
export NODE_PATH=/usr/share/nodejs
export EMSDK_PYTHON=/usr/bin/python3
export CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}"
