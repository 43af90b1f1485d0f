gaitsweep_add_library(learn
  SOURCES src/knn.cpp src/tree.cpp
  DEPS Eigen3::Eigen)
