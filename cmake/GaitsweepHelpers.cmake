# Helpers that give every project target the same warnings and layout.

set(GAITSWEEP_WARNINGS -Wall -Wextra -Wpedantic -Werror)

# gaitsweep_add_library(NAME SOURCES... [DEPS ...])
#   A module library `gaitsweep_NAME` with alias `gaitsweep::NAME`, public headers in include/.
function(gaitsweep_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(gaitsweep_${name} ${ARG_SOURCES})
  add_library(gaitsweep::${name} ALIAS gaitsweep_${name})
  target_include_directories(gaitsweep_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(gaitsweep_${name} PRIVATE ${GAITSWEEP_WARNINGS})
  target_link_libraries(gaitsweep_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# gaitsweep_add_test(NAME SOURCES... [DEPS ...])
#   A GoogleTest executable registered with CTest. It runs in the build tree (whatever a
#   test writes stays there); it reads models/ and configs/ through GAITSWEEP_SOURCE_DIR.
function(gaitsweep_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${GAITSWEEP_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE GAITSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} DISCOVERY_TIMEOUT 60)
endfunction()
