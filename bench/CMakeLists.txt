# bench/ - figures, never tests (ref: shared/style.md "Benchmarks are separate from tests"): nothing here
# is registered with CTest and nothing asserts a timing.
#
#   cmake --preset native-release && cmake --build build --target bench_eval && build/bin/bench_eval
#
# Built with the project's default flags for the build type (Release: -O3, asserts kept on, no -march)
# so the figures are those users get; the binary lands in build/bin with the rest.
add_executable(bench_eval bench_eval.cpp)
target_link_libraries(bench_eval PRIVATE aff_engine)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(bench_eval PRIVATE -Wall -Wextra)
endif()

# Loading a GoogleNews-sized word2vec binary (written to /tmp and deleted) and similarity calls.
add_executable(bench_vectors bench_vectors.cpp)
target_link_libraries(bench_vectors PRIVATE aff_native)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(bench_vectors PRIVATE -Wall -Wextra)
endif()

# Reward scoring rate per profile on real and varied responses.
add_executable(bench_reward bench_reward.cpp)
target_link_libraries(bench_reward PRIVATE aff_engine)
target_compile_definitions(bench_reward PRIVATE AFF_FIXTURES_DIR="${CMAKE_SOURCE_DIR}/tests/fixtures")
