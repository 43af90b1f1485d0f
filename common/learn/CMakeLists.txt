# The learners, the model file and the Predictor (no ZeroMQ, no SQL): kNN, tree, polynomial ridge, SVR (libsvm), GPR (kriging), GMM.
find_path(LIBSVM_INCLUDE_DIR libsvm/svm.h REQUIRED)
find_library(LIBSVM_LIBRARY svm REQUIRED)
if(NOT TARGET libsvm::libsvm)
  add_library(libsvm::libsvm UNKNOWN IMPORTED)
  set_target_properties(libsvm::libsvm PROPERTIES IMPORTED_LOCATION ${LIBSVM_LIBRARY}
                                                  INTERFACE_INCLUDE_DIRECTORIES ${LIBSVM_INCLUDE_DIR})
endif()
find_package(Threads REQUIRED)

gaitsweep_add_library(learn
  SOURCES src/learner.cpp src/registry.cpp src/knn.cpp src/tree.cpp src/poly.cpp src/svr.cpp src/gpr.cpp src/gmm.cpp
          src/model_file.cpp
  DEPS Eigen3::Eigen gaitsweep::spline
  PRIVATE_DEPS libsvm::libsvm Threads::Threads gaitsweep::proto gaitsweep::model)
