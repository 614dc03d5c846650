# aff_net: the OpenAI-compatible HTTP client (libcurl, Debian libcurl4-openssl-dev) and the commands that
# drive servers with it: infer, judge, rewrite, engine.
find_package(CURL REQUIRED)
add_library(aff_net STATIC http_client.cpp net_common.cpp infer_cmd.cpp judge_cmd.cpp rewrite_cmd.cpp
            engine_cmd.cpp)
target_link_libraries(aff_net PUBLIC aff_native PRIVATE CURL::libcurl)
target_include_directories(aff_net SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
target_compile_options(aff_net PRIVATE -Wall -Wextra)
