# The dashboard: a live web page of a sweep and its JSON endpoints, over HTTP (cpp-httplib,
# Debian's libcpp-httplib-dev), from the database opened read-only. Only this module includes
# an HTTP library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
gaitsweep_add_library(dashboard
  SOURCES src/api.cpp src/server.cpp
  DEPS gaitsweep::store gaitsweep::pipeline nlohmann_json::nlohmann_json
  PRIVATE_DEPS gaitsweep::report PkgConfig::HTTPLIB)
