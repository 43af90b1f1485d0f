find_package(LAPACK REQUIRED)

# The condensed KKT solver (the algorithm; static, tested on its own).
gaitsweep_add_library(kkt SOURCES src/condensed.cpp PRIVATE_DEPS LAPACK::LAPACK)

# Its door into Ipopt: the MA27 calling convention in a shared library named libhsl.so, the
# name under which Ipopt's linear-solver loader looks for MA27 (src/ma27.cpp). Whatever links
# it has it loaded, and Ipopt's `linear_solver ma27` then runs gaitsweep::kkt. Installed into
# <libdir>/gaitsweep, out of the way of any real HSL library.
add_library(gaitsweep_kkt_ma27 SHARED src/ma27.cpp)
add_library(gaitsweep::kkt_ma27 ALIAS gaitsweep_kkt_ma27)
set_target_properties(gaitsweep_kkt_ma27 PROPERTIES OUTPUT_NAME hsl)
target_include_directories(gaitsweep_kkt_ma27 PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_options(gaitsweep_kkt_ma27 PRIVATE ${GAITSWEEP_WARNINGS})
target_link_libraries(gaitsweep_kkt_ma27 PRIVATE gaitsweep::kkt)
set(GAITSWEEP_PRIVATE_LIBDIR ${CMAKE_INSTALL_LIBDIR}/gaitsweep CACHE INTERNAL "Where libhsl.so is installed")
install(TARGETS gaitsweep_kkt_ma27 LIBRARY DESTINATION ${GAITSWEEP_PRIVATE_LIBDIR})
