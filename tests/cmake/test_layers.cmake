# test_layers.cmake - cmake/layers.cmake on a scratch project (layers_fixture/) with planted violations:
# each case must fail to configure with a message naming the offending target and what it reached, and
# the clean case must configure. Run as
#   cmake -DAFF_SOURCE_DIR=<repo> -DAFF_WORK_DIR=<scratch folder> -P tests/cmake/test_layers.cmake
# Expected texts are written by hand from the rules in cmake/layers.cmake's header.
set(fixture ${AFF_SOURCE_DIR}/tests/cmake/layers_fixture)
file(REMOVE_RECURSE ${AFF_WORK_DIR})
set(failures 0)
set(checks 0)

function(configure_case plant out_rc out_text)
  set(bin ${AFF_WORK_DIR})  # one build folder: the compiler is detected once, each case re-configures
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${fixture} -B ${bin} -G Ninja -DAFF_PLANT=${plant}
                          -DAFF_LAYERS_CMAKE=${AFF_SOURCE_DIR}/cmake/layers.cmake
                  RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
  set(${out_rc} ${rc} PARENT_SCOPE)
  set(${out_text} "${o}${e}" PARENT_SCOPE)
endfunction()

# cond: a condition as a list, e.g. "rc;EQUAL;0" (one if() argument per element).
macro(expect cond what)
  math(EXPR checks "${checks} + 1")
  set(aff_cond ${cond})
  if(${aff_cond})
    message(STATUS "ok: ${what}")
  else()
    math(EXPR failures "${failures} + 1")
    message(STATUS "FAILED: ${what}\n${text}")
  endif()
endmacro()

# The clean layout configures, and the check ran on all its targets (fx_engine, fx_shared,
# fx_shared_iface, fx_native, fx_web).
configure_case(none rc text)
expect("rc;EQUAL;0" "the clean fixture configures")
string(FIND "${text}" "Layer check: 5 targets, no layer violation" at)
expect("at;GREATER;-1" "the clean fixture reports 5 targets checked")

# case; the text the failure must contain (hand-written from the rules)
set(cases
  "web_links_native|target 'fx_web' (web/, layer web) links 'fx_native' (layer native) through LINK_LIBRARIES: web/ may depend on engine, shared, web only"
  "web_links_native_alias|target 'fx_web' (web/, layer web) links 'fx::native' (layer native)"
  "web_includes_native|target 'fx_web' (web/, layer web) has the include directory '${fixture}/native' (layer native) in INCLUDE_DIRECTORIES"
  "web_compiles_native|target 'fx_web' (web/, layer web) compiles '${fixture}/native/native.c' (layer native)"
  "web_source_includes_native|target 'fx_web' (web/, layer web): '${fixture}/web/web_reach.c' includes '${fixture}/native/native.h' (layer native)"
  "engine_links_shared|target 'fx_engine' (engine/, layer engine) links 'fx_shared' (layer shared) through LINK_LIBRARIES: engine/ may depend on engine only"
  "shared_iface_links_native|target 'fx_shared_iface' (shared/, layer shared) links 'fx_native' (layer native) through INTERFACE_LINK_LIBRARIES: shared/ may depend on engine, shared only"
)
foreach(c IN LISTS cases)
  string(FIND "${c}" "|" bar)
  string(SUBSTRING "${c}" 0 ${bar} plant)
  math(EXPR from "${bar} + 1")
  string(SUBSTRING "${c}" ${from} -1 want)
  configure_case(${plant} rc text)
  expect("NOT;rc;EQUAL;0" "${plant}: configure fails")
  string(FIND "${text}" "${want}" at)
  expect("at;GREATER;-1" "${plant}: the message names the target and the link")
  string(FIND "${text}" "1 violation(s)" at)
  expect("at;GREATER;-1" "${plant}: exactly one violation is reported")
endforeach()

message(STATUS "${checks} checks, ${failures} failed")
if(failures GREATER 0)
  message(FATAL_ERROR "the layer check misbehaved in ${failures} of ${checks} checks")
endif()
