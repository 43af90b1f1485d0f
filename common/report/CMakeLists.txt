# The report (the paper's tables and figures from a sweep database, as HTML with Vega charts
# and as SVG and PNG files rendered by headless Chromium) and the web assets the dashboard
# serves. Vega comes from the npm registry, pinned by version and SHA-256, and is compiled
# into the library: nothing is fetched when a report or the dashboard is viewed.
set(GAITSWEEP_VEGA_VERSION 5.30.0)
set(GAITSWEEP_VEGA_SHA256 96352a8d06d34f3263ff60404024a8e8acb9bcbcbb2e4a54e8df0bdd3ffa9a89)      # the npm tarball
set(GAITSWEEP_VEGA_JS_SHA256 e432c751a6363f4a61da62920cc7d7ebd13cf09d82949f8f486248f8071dc3ce)   # its build/vega.min.js
set(GAITSWEEP_VEGA_JS "" CACHE FILEPATH
    "vega.min.js ${GAITSWEEP_VEGA_VERSION} to embed (empty: download it from the npm registry)")
if(NOT GAITSWEEP_VEGA_JS)
  set(vega_dir ${CMAKE_BINARY_DIR}/_deps/vega-${GAITSWEEP_VEGA_VERSION})
  set(vega_tgz ${vega_dir}/vega-${GAITSWEEP_VEGA_VERSION}.tgz)
  if(NOT EXISTS ${vega_dir}/package/build/vega.min.js)
    message(STATUS "Downloading vega ${GAITSWEEP_VEGA_VERSION} from the npm registry")
    file(DOWNLOAD https://registry.npmjs.org/vega/-/vega-${GAITSWEEP_VEGA_VERSION}.tgz ${vega_tgz}
         EXPECTED_HASH SHA256=${GAITSWEEP_VEGA_SHA256} STATUS vega_status TLS_VERIFY ON)
    list(GET vega_status 0 vega_code)
    if(NOT vega_code EQUAL 0)
      list(GET vega_status 1 vega_message)
      message(FATAL_ERROR "Cannot download vega ${GAITSWEEP_VEGA_VERSION}: ${vega_message}. "
                          "Download vega-${GAITSWEEP_VEGA_VERSION}.tgz by hand and pass "
                          "-DGAITSWEEP_VEGA_JS=<its package/build/vega.min.js>.")
    endif()
    file(ARCHIVE_EXTRACT INPUT ${vega_tgz} DESTINATION ${vega_dir} PATTERNS package/build/vega.min.js)
  endif()
  set(GAITSWEEP_VEGA_JS ${vega_dir}/package/build/vega.min.js)
endif()
# Whatever its origin (downloaded, given, copied in), the file embedded is the pinned one.
file(SHA256 ${GAITSWEEP_VEGA_JS} vega_js_sha256)
if(NOT vega_js_sha256 STREQUAL GAITSWEEP_VEGA_JS_SHA256)
  message(FATAL_ERROR "${GAITSWEEP_VEGA_JS} is not vega ${GAITSWEEP_VEGA_VERSION}'s vega.min.js "
                      "(SHA-256 ${vega_js_sha256}, expected ${GAITSWEEP_VEGA_JS_SHA256})")
endif()

set(report_assets ${GAITSWEEP_VEGA_JS} ${CMAKE_CURRENT_SOURCE_DIR}/assets/charts.js
    ${CMAKE_CURRENT_SOURCE_DIR}/assets/report.js ${CMAKE_CURRENT_SOURCE_DIR}/assets/page.css
    ${CMAKE_CURRENT_SOURCE_DIR}/assets/dashboard.js)
set_source_files_properties(src/assets.cpp PROPERTIES OBJECT_DEPENDS "${report_assets}")

gaitsweep_add_library(report
  SOURCES src/assets.cpp src/sections.cpp src/page.cpp src/render.cpp src/report.cpp
  DEPS gaitsweep::store nlohmann_json::nlohmann_json
  PRIVATE_DEPS gaitsweep::pipeline gaitsweep::learn gaitsweep::config)
target_compile_definitions(gaitsweep_report PRIVATE
  GAITSWEEP_VEGA_JS_PATH="${GAITSWEEP_VEGA_JS}"
  GAITSWEEP_ASSET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets"
  GAITSWEEP_VEGA_VERSION="${GAITSWEEP_VEGA_VERSION}")
