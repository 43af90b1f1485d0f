gaitsweep_add_library(model
  SOURCES src/urdf_loader.cpp src/dynamics.cpp
  DEPS Eigen3::Eigen gaitsweep::identity
  PRIVATE_DEPS urdfdom::urdfdom_model console_bridge)
