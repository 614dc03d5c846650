cmake_minimum_required(VERSION 3.20)
project(affordance_studio VERSION 0.1.0 LANGUAGES C CXX)

# One target per layer: aff_engine (portable core) is built everywhere; native/ (the CLI and host
# adapters) only natively; web/ only with Emscripten. Options default to PROJECT_IS_TOP_LEVEL.
option(AFF_BUILD_TESTS "Build the test executables" ${PROJECT_IS_TOP_LEVEL})
option(AFF_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(AFF_BUILD_TOOLS "Build the generators under tools/" ${PROJECT_IS_TOP_LEVEL})

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the Python module links the static layers
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Header-only third-party libraries (Debian's nlohmann-json3-dev and libstb-dev) are reached through a
# private folder of links, so that em++ never sees -I/usr/include (ref: docs/reference/toolchain.md).
set(AFF_THIRD_PARTY_INCLUDE ${CMAKE_BINARY_DIR}/third_party_include)
file(MAKE_DIRECTORY ${AFF_THIRD_PARTY_INCLUDE})
foreach(dep nlohmann stb)
  if(NOT EXISTS /usr/include/${dep})
    message(FATAL_ERROR "/usr/include/${dep} is missing: run tools/setup.sh (installs nlohmann-json3-dev, libstb-dev)")
  endif()
  if(NOT EXISTS ${AFF_THIRD_PARTY_INCLUDE}/${dep})
    file(CREATE_LINK /usr/include/${dep} ${AFF_THIRD_PARTY_INCLUDE}/${dep} SYMBOLIC)
  endif()
endforeach()

# Asserts for bugs stay on in every build (CONTRIBUTING.md "Errors"): never define NDEBUG.
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE}")
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")

if(AFF_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(engine)
# Dear ImGui (cmake/imgui.cmake) and shared/, built for web/ and the native window: the GrabCut library,
# and the review studio's UI when Dear ImGui is there.
include(cmake/imgui.cmake)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/shared/CMakeLists.txt)
  add_subdirectory(shared)
endif()
if(EMSCRIPTEN)
  add_subdirectory(web)
else()
  add_subdirectory(native)
  if(AFF_BUILD_TOOLS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/CMakeLists.txt)
    add_subdirectory(tools)
  endif()
  if(AFF_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
    add_subdirectory(bench)
  endif()
endif()
if(AFF_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
# The layer check (cmake/layers.cmake): configuring fails when a target links, includes or compiles a
# layer it may not depend on (CONTRIBUTING.md "Layers").
include(cmake/layers.cmake)
aff_layers_check(${CMAKE_CURRENT_SOURCE_DIR})
