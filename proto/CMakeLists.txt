# The wire protocol: generated C++ plus transport-agnostic framing helpers (no ZeroMQ here).
find_package(Protobuf REQUIRED)

add_library(gaitsweep_proto gaitsweep.proto model.proto src/wire.cpp)
add_library(gaitsweep::proto ALIAS gaitsweep_proto)
protobuf_generate(TARGET gaitsweep_proto LANGUAGE cpp APPEND_PATH
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(gaitsweep_proto PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>
                                                  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(gaitsweep_proto PUBLIC protobuf::libprotobuf)
# Generated sources are not ours: warnings only on src/.
set_source_files_properties(src/wire.cpp PROPERTIES COMPILE_OPTIONS "${GAITSWEEP_WARNINGS}")
