# layers.cmake - the layer check: configuring FAILS when a target of ours links, includes or compiles a
# layer it may not depend on (CONTRIBUTING.md "Layers").
#
#   include(cmake/layers.cmake)
#   aff_layers_check(${CMAKE_SOURCE_DIR})   # at the very end of the top-level CMakeLists.txt
#
# A target's layer is the top folder of its SOURCE_DIR below the given root: engine/, shared/, native/,
# web/. Targets elsewhere (tests/, tools/, bench/, cmake/ helpers such as aff_imgui) and imported targets
# (Debian's OpenCV, PkgConfig::...) have no layer and are never checked, nor count as a dependency.
# What each layer may depend on (itself always included):
#   engine   nothing of ours
#   shared   engine
#   native   engine, shared
#   web      engine, shared
# A dependency is any of, on a target of a layer:
#   - a link: LINK_LIBRARIES or INTERFACE_LINK_LIBRARIES naming a target (aliases resolved,
#     $<LINK_ONLY:...> unwrapped) whose layer is another;
#   - an include: INCLUDE_DIRECTORIES or INTERFACE_INCLUDE_DIRECTORIES pointing into another layer's
#     folder ($<BUILD_INTERFACE:...> unwrapped);
#   - a source: SOURCES (or INTERFACE_SOURCES) naming a file in another layer's folder, or a source whose
#     #include "..." resolves, from the file's own folder, into another layer's folder.
# Every violation is listed (target, its folder, the offending link / include / source) before the one
# FATAL_ERROR. Other generator expressions are skipped: the check reads what configure knows.
# The check is tested on a scratch project with planted violations (tests/cmake/test_layers.cmake).
include_guard(GLOBAL)

set(AFF_LAYERS engine shared native web)
set(AFF_LAYER_ALLOWS_engine engine)
set(AFF_LAYER_ALLOWS_shared engine shared)
set(AFF_LAYER_ALLOWS_native engine shared native)
set(AFF_LAYER_ALLOWS_web engine shared web)

# The layer of a path (absolute) below `root`: its first folder when that is a layer, else "".
function(aff_layer_of_path root path out)
  set(layer "")
  cmake_path(IS_PREFIX root "${path}" NORMALIZE below)
  if(below)
    cmake_path(RELATIVE_PATH path BASE_DIRECTORY "${root}" OUTPUT_VARIABLE rel)
    string(REGEX REPLACE "/.*" "" top "${rel}")
    if(top IN_LIST AFF_LAYERS)
      set(layer ${top})
    endif()
  endif()
  set(${out} "${layer}" PARENT_SCOPE)
endfunction()

# All build-system targets defined in `dir` and its subdirectories.
function(aff_layers_collect_targets dir out)
  get_property(targets DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    aff_layers_collect_targets("${sub}" more)
    list(APPEND targets ${more})
  endforeach()
  set(${out} "${targets}" PARENT_SCOPE)
endfunction()

# The layer of a target ("" for imported targets and targets outside the layers).
function(aff_layer_of_target root tgt out)
  set(layer "")
  if(TARGET "${tgt}")
    get_target_property(aliased "${tgt}" ALIASED_TARGET)
    if(aliased)
      set(tgt "${aliased}")
    endif()
    get_target_property(imported "${tgt}" IMPORTED)
    if(NOT imported)
      get_target_property(sdir "${tgt}" SOURCE_DIR)
      aff_layer_of_path("${root}" "${sdir}" layer)
    endif()
  endif()
  set(${out} "${layer}" PARENT_SCOPE)
endfunction()

# A link item as a plain name: $<LINK_ONLY:x> -> x; "::@(...)" directory markers and other generator
# expressions -> "".
function(aff_layers_link_name item out)
  set(name "${item}")
  if(name MATCHES "^\\$<LINK_ONLY:([^$<>]+)>$")
    set(name "${CMAKE_MATCH_1}")
  endif()
  if(name MATCHES "^::@" OR name MATCHES "\\$<")
    set(name "")
  endif()
  set(${out} "${name}" PARENT_SCOPE)
endfunction()

# A path item as an absolute path: $<BUILD_INTERFACE:p> -> p; other generator expressions -> "".
function(aff_layers_path item base out)
  set(p "${item}")
  if(p MATCHES "^\\$<BUILD_INTERFACE:([^$<>]+)>$")
    set(p "${CMAKE_MATCH_1}")
  endif()
  if(p MATCHES "\\$<" OR p STREQUAL "")
    set(p "")
  elseif(NOT IS_ABSOLUTE "${p}")
    cmake_path(ABSOLUTE_PATH p BASE_DIRECTORY "${base}" NORMALIZE)
  else()
    cmake_path(NORMAL_PATH p)
  endif()
  set(${out} "${p}" PARENT_SCOPE)
endfunction()

function(aff_layers_check root)
  cmake_path(NORMAL_PATH root)
  aff_layers_collect_targets("${root}" targets)
  set(violations "")
  set(reported "")
  foreach(tgt IN LISTS targets)
    aff_layer_of_target("${root}" "${tgt}" layer)
    if(layer STREQUAL "")
      continue()
    endif()
    get_target_property(sdir "${tgt}" SOURCE_DIR)
    cmake_path(RELATIVE_PATH sdir BASE_DIRECTORY "${root}" OUTPUT_VARIABLE where)
    set(allowed ${AFF_LAYER_ALLOWS_${layer}})
    string(REPLACE ";" ", " allowed_text "${allowed}")
    set(rule "${layer}/ may depend on ${allowed_text} only")
    get_target_property(type "${tgt}" TYPE)
    set(link_props "")
    set(include_props "")
    set(source_props "")
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      set(link_props LINK_LIBRARIES)
      set(include_props INCLUDE_DIRECTORIES)
      set(source_props SOURCES)
    endif()
    list(APPEND link_props INTERFACE_LINK_LIBRARIES)
    list(APPEND include_props INTERFACE_INCLUDE_DIRECTORIES)
    list(APPEND source_props INTERFACE_SOURCES)
    foreach(prop IN LISTS link_props)
      get_target_property(items "${tgt}" ${prop})
      if(NOT items)
        continue()
      endif()
      foreach(item IN LISTS items)
        aff_layers_link_name("${item}" name)
        if(name STREQUAL "")
          continue()
        endif()
        aff_layer_of_target("${root}" "${name}" dep)
        if(NOT dep STREQUAL "" AND NOT dep IN_LIST allowed AND NOT "${tgt}|${name}" IN_LIST reported)
          list(APPEND reported "${tgt}|${name}")  # a PRIVATE link of a static library is in both properties
          list(APPEND violations "target '${tgt}' (${where}/, layer ${layer}) links '${name}' (layer ${dep}) through ${prop}: ${rule}")
        endif()
      endforeach()
    endforeach()
    foreach(prop IN LISTS include_props)
      get_target_property(items "${tgt}" ${prop})
      if(NOT items)
        continue()
      endif()
      foreach(item IN LISTS items)
        aff_layers_path("${item}" "${sdir}" p)
        if(p STREQUAL "")
          continue()
        endif()
        aff_layer_of_path("${root}" "${p}" dep)
        if(NOT dep STREQUAL "" AND NOT dep IN_LIST allowed)
          list(APPEND violations "target '${tgt}' (${where}/, layer ${layer}) has the include directory '${p}' (layer ${dep}) in ${prop}: ${rule}")
        endif()
      endforeach()
    endforeach()
    foreach(prop IN LISTS source_props)
      get_target_property(items "${tgt}" ${prop})
      if(NOT items)
        continue()
      endif()
      foreach(item IN LISTS items)
        aff_layers_path("${item}" "${sdir}" p)
        if(p STREQUAL "")
          continue()
        endif()
        aff_layer_of_path("${root}" "${p}" dep)
        if(NOT dep STREQUAL "" AND NOT dep IN_LIST allowed)
          list(APPEND violations "target '${tgt}' (${where}/, layer ${layer}) compiles '${p}' (layer ${dep}): ${rule}")
        elseif(p MATCHES "\\.(c|cc|cpp|cxx|h|hpp)$" AND EXISTS "${p}")
          # #include "x" resolved against the file's own folder (a relative reach across layers).
          file(STRINGS "${p}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"[^\"]+\"")
          cmake_path(GET p PARENT_PATH pdir)
          foreach(line IN LISTS lines)
            string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]+)\".*" "\\1" inc "${line}")
            cmake_path(ABSOLUTE_PATH inc BASE_DIRECTORY "${pdir}" NORMALIZE OUTPUT_VARIABLE ip)
            if(EXISTS "${ip}")
              aff_layer_of_path("${root}" "${ip}" dep)
              if(NOT dep STREQUAL "" AND NOT dep IN_LIST allowed)
                list(APPEND violations "target '${tgt}' (${where}/, layer ${layer}): '${p}' includes '${ip}' (layer ${dep}): ${rule}")
              endif()
            endif()
          endforeach()
        endif()
      endforeach()
    endforeach()
  endforeach()
  if(violations)
    list(LENGTH violations n)
    string(REPLACE ";" "\n  " text "${violations}")
    message(FATAL_ERROR "layer check (cmake/layers.cmake): ${n} violation(s):\n  ${text}\n"
                        "Move the shared code down a layer (engine/ or shared/) instead of reaching across; "
                        "CONTRIBUTING.md \"Layers\" lists what each layer may depend on.")
  endif()
  list(LENGTH targets n)
  message(STATUS "Layer check: ${n} targets, no layer violation")
endfunction()
