# What other programs embed: the predictor and the polish as shared libraries with a CMake
# package (find_package(gaitsweep)), the Python module, and the data files with which an
# installed gaitsweep runs from any folder.
include(CMakePackageConfigHelpers)

# gaitsweep_shared(TARGET NAME): a shared library installed as libgaitsweep_NAME.so and exported
# as gaitsweep::NAME, versioned with the project.
function(gaitsweep_shared target name)
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME gaitsweep_${name} EXPORT_NAME ${name}
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  target_compile_options(${target} PRIVATE ${GAITSWEEP_WARNINGS})
  # Code that includes these headers is compiled for the same instruction set: the library
  # needs it anyway, and Eigen's alignment of the vectors that cross the interface follows it.
  if(GAITSWEEP_ARCH)
    target_compile_options(${target} INTERFACE -march=${GAITSWEEP_ARCH})
  endif()
endfunction()

# gaitsweep::predictor: the model file and the learners (no Ipopt, no ZeroMQ, no SQLite).
# The spline is compiled in whole (a planner may use all of it); the learners come whole
# from their archive.
add_library(gaitsweep_predictor_shared SHARED src/predictor.cpp ${PROJECT_SOURCE_DIR}/common/spline/src/bspline.cpp)
add_library(gaitsweep::predictor ALIAS gaitsweep_predictor_shared)
gaitsweep_shared(gaitsweep_predictor_shared predictor)
target_compile_definitions(gaitsweep_predictor_shared PRIVATE GAITSWEEP_VERSION="${PROJECT_VERSION}")
target_include_directories(gaitsweep_predictor_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/common/learn/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/common/spline/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gaitsweep_predictor_shared
  PUBLIC Eigen3::Eigen
  PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,gaitsweep::learn>")

# gaitsweep::polish: the polish over the predictor; the solver and the config stay inside.
# Its sources are the polish library's own (one list, in common/polish).
get_target_property(polish_sources gaitsweep_polish SOURCES)
list(TRANSFORM polish_sources PREPEND ${PROJECT_SOURCE_DIR}/common/polish/)
add_library(gaitsweep_polish_shared SHARED ${polish_sources})
add_library(gaitsweep::polish_shared ALIAS gaitsweep_polish_shared)
gaitsweep_shared(gaitsweep_polish_shared polish)
target_include_directories(gaitsweep_polish_shared PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/common/polish/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gaitsweep_polish_shared
  PUBLIC gaitsweep_predictor_shared
  PRIVATE gaitsweep::config gaitsweep::gait)
# The solver's KKT door, libhsl.so (common/kkt), is installed in <libdir>/gaitsweep.
set_target_properties(gaitsweep_polish_shared PROPERTIES INSTALL_RPATH "$ORIGIN/gaitsweep")

# gaitsweep::planner: walks of any sequence of steps from a model file (plan::Planner, the
# blend of eq. 10, inverse dynamics on it). The planner, the robot model and the trajectory
# sampling are compiled in; no Ipopt, ZeroMQ, SQLite or Simbody.
add_library(gaitsweep_planner_shared SHARED
  ${PROJECT_SOURCE_DIR}/common/plan/src/walk.cpp ${PROJECT_SOURCE_DIR}/common/plan/src/planner.cpp
  ${PROJECT_SOURCE_DIR}/common/gait/src/trajectory.cpp
  ${PROJECT_SOURCE_DIR}/common/model/src/urdf_loader.cpp ${PROJECT_SOURCE_DIR}/common/model/src/dynamics.cpp)
add_library(gaitsweep::planner_shared ALIAS gaitsweep_planner_shared)
gaitsweep_shared(gaitsweep_planner_shared planner)
target_include_directories(gaitsweep_planner_shared PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/common/plan/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/common/gait/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/common/model/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/common/identity/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gaitsweep_planner_shared
  PUBLIC gaitsweep_predictor_shared
  PRIVATE gaitsweep::identity urdfdom::urdfdom_model console_bridge)

install(TARGETS gaitsweep_predictor_shared gaitsweep_polish_shared gaitsweep_planner_shared EXPORT gaitsweepTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
# The planner's headers: the walk planner, and the few gait and model headers its own include.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/common/plan/include/ ${PROJECT_SOURCE_DIR}/common/model/include/
                  ${PROJECT_SOURCE_DIR}/common/identity/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_SOURCE_DIR}/common/gait/include/gaitsweep/gait/task.hpp
              ${PROJECT_SOURCE_DIR}/common/gait/include/gaitsweep/gait/trajectory.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gaitsweep/gait)
install(DIRECTORY include/ ${PROJECT_SOURCE_DIR}/common/learn/include/ ${PROJECT_SOURCE_DIR}/common/spline/include/
                  ${PROJECT_SOURCE_DIR}/common/polish/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT gaitsweepTargets NAMESPACE gaitsweep:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gaitsweep)
configure_package_config_file(gaitsweepConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/gaitsweepConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gaitsweep PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gaitsweepConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gaitsweepConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/gaitsweepConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gaitsweep)

# The default config and robot: an installed gaitsweep finds them in <prefix>/share/gaitsweep.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs ${PROJECT_SOURCE_DIR}/models DESTINATION ${CMAKE_INSTALL_DATADIR}/gaitsweep)

# The Python module `gaitsweep` (pybind11 from Debian, for Debian's python3 and numpy).
if(GAITSWEEP_BUILD_PYTHON)
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  set(GAITSWEEP_PYTHON ${Python3_EXECUTABLE} CACHE INTERNAL "The Python the module is built for (its tests run it)")
  pybind11_add_module(gaitsweep_python python/module.cpp)
  set_target_properties(gaitsweep_python PROPERTIES OUTPUT_NAME gaitsweep
                        LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
  target_compile_options(gaitsweep_python PRIVATE ${GAITSWEEP_WARNINGS})
  target_link_libraries(gaitsweep_python PRIVATE gaitsweep::polish gaitsweep::plan gaitsweep::learn gaitsweep::gait)
  set(GAITSWEEP_PYTHON_DIR lib/python3/dist-packages CACHE STRING
      "Where the Python module is installed, relative to the prefix (Debian's python3 reads <prefix>/lib/python3/dist-packages)")
  file(RELATIVE_PATH kkt_dir /${GAITSWEEP_PYTHON_DIR} /${GAITSWEEP_PRIVATE_LIBDIR})
  set_target_properties(gaitsweep_python PROPERTIES INSTALL_RPATH "$ORIGIN/${kkt_dir}")
  install(TARGETS gaitsweep_python LIBRARY DESTINATION ${GAITSWEEP_PYTHON_DIR})
endif()
