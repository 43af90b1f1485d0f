# The hashes that identify a robot, a problem and a model file (no dependencies).
gaitsweep_add_library(identity SOURCES src/identity.cpp)
