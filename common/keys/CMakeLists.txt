gaitsweep_add_library(keys SOURCES src/keys.cpp)
