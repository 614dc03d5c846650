# Host-only adapters and the `affordance` CLI. CLI11 (Debian libcli11-dev) parses the command line.
find_package(Threads REQUIRED)

add_library(aff_native STATIC
  io/files.cpp
  io/dataset_io.cpp
  io/vectors_io.cpp
  io/similarity_io.cpp
  cli/eval_cmd.cpp
  cli/mask_cmd.cpp
  cli/reward_cmd.cpp
)
target_include_directories(aff_native PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(aff_native SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
target_link_libraries(aff_native PUBLIC aff_engine Threads::Threads)
target_compile_options(aff_native PRIVATE -Wall -Wextra)

add_executable(affordance cli/main.cpp)
target_link_libraries(affordance PRIVATE aff_native)
target_include_directories(affordance SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})

add_subdirectory(python)
