gaitsweep_add_library(learn
  SOURCES src/knn.cpp
  DEPS Eigen3::Eigen)
