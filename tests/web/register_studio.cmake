# The review studio in Chromium (tests/web/test_studio.js): a real `affordance review` process, the wasm
# studio bundle, Debian's Chromium through playwright-core. Needs the wasm build beside this one
# (tools/build.sh wasm -> build/wasm/studio). Screenshots land in ${CMAKE_BINARY_DIR}/screenshots.
set(AFF_STUDIO_BUNDLE ${CMAKE_SOURCE_DIR}/build/wasm/studio CACHE PATH
    "The wasm studio bundle (index.html, studio.js, studio.wasm, ort/) the browser test serves")
set(AFF_NODE_MODULES ${CMAKE_SOURCE_DIR}/build/third_party/node/node_modules CACHE PATH
    "npm packages (playwright-core) tools/setup.sh installs")
set(AFF_CHROMIUM /usr/lib/chromium/chromium CACHE FILEPATH "Chromium for the browser tests")
find_program(AFF_STUDIO_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT AFF_NODE)
  message(STATUS "studio_browser test: node missing (run tools/setup.sh): not registered")
elseif(NOT EXISTS ${AFF_CHROMIUM})
  message(STATUS "studio_browser test: ${AFF_CHROMIUM} missing (run tools/setup.sh): not registered")
elseif(NOT EXISTS ${AFF_NODE_MODULES}/playwright-core)
  message(STATUS "studio_browser test: playwright-core missing in ${AFF_NODE_MODULES} (run tools/setup.sh): not registered")
elseif(NOT AFF_STUDIO_PYTHON)
  message(STATUS "studio_browser test: /usr/bin/python3 missing (run tools/setup.sh): not registered")
elseif(TARGET affordance)
  add_test(NAME studio_browser
           COMMAND ${AFF_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/test_studio.js
                   --affordance $<TARGET_FILE:affordance> --bundle ${AFF_STUDIO_BUNDLE}
                   --node-modules ${AFF_NODE_MODULES} --chromium ${AFF_CHROMIUM} --python ${AFF_STUDIO_PYTHON}
                   --source ${CMAKE_SOURCE_DIR} --screenshots ${CMAKE_BINARY_DIR}/screenshots)
  set_tests_properties(studio_browser PROPERTIES LABELS "browser;integration" TIMEOUT 240)
endif()
