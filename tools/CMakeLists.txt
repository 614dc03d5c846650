# Generators for committed data (native only; the top-level CMakeLists adds this folder when
# AFF_BUILD_TOOLS is on).
#
# gen_sample renders the bundled sample dataset and its simulated predictions:
#   cmake --build build --target gen_sample && build/bin/gen_sample --out assets/sample
add_executable(gen_sample gen_sample.cpp)
target_link_libraries(gen_sample PRIVATE aff_engine)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(gen_sample PRIVATE -Wall -Wextra -Wpedantic)
endif()
