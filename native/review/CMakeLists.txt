# aff_review: `affordance review` (the local server for the studio) and its native window.
add_library(aff_review STATIC review_cmd.cpp)
target_link_libraries(aff_review PUBLIC aff_native)
target_include_directories(aff_review SYSTEM PRIVATE ${AFF_THIRD_PARTY_INCLUDE})
