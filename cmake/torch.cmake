# libtorch, optional: -DAFF_TORCH=auto (default: use it when found) | on (required) | off.
# Debian: libtorch-dev 1.13 (tools/setup.sh). GPU hosts: the libtorch inside an installed PyTorch, found
# through -DCMAKE_PREFIX_PATH=$(python3 -c 'import torch;print(torch.utils.cmake_prefix_path)') or -DTorch_DIR.
# Defines the target aff_reasoner (native/reasoner): the real model when libtorch is found, else a stub
# whose calls say how to enable it. wasm never includes this file.
set(AFF_TORCH auto CACHE STRING "Build the libtorch reasoner: auto | on | off")
set_property(CACHE AFF_TORCH PROPERTY STRINGS auto on off)
set(AFF_HAVE_TORCH OFF)
if(NOT AFF_TORCH STREQUAL "off")
  if(AFF_TORCH STREQUAL "on")
    find_package(Torch REQUIRED)
  else()
    find_package(Torch QUIET)
  endif()
  if(Torch_FOUND OR TORCH_FOUND)
    set(AFF_HAVE_TORCH ON)
    message(STATUS "libtorch found (${TORCH_INSTALL_PREFIX}): the local reasoner is built")
  else()
    message(STATUS "libtorch not found: the model commands are built as stubs (install libtorch-dev or set Torch_DIR; -DAFF_TORCH=on to require it)")
  endif()
endif()
