find_package(SQLite3 REQUIRED)
gaitsweep_add_library(store
  SOURCES src/store.cpp
  PRIVATE_DEPS SQLite::SQLite3)
