# aff_net: the OpenAI-compatible HTTP client (libcurl) and the commands that drive servers with it.
add_library(aff_net STATIC infer_cmd.cpp judge_cmd.cpp rewrite_cmd.cpp engine_cmd.cpp)
target_link_libraries(aff_net PUBLIC aff_native)
target_include_directories(aff_net SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
