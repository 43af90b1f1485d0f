# The learners, the model file and the Predictor (no ZeroMQ, no SQL): kNN, tree, polynomial ridge, SVR (our SMO on a dense kernel matrix), GPR (kriging), GMM.
find_package(Threads REQUIRED)

gaitsweep_add_library(learn
  SOURCES src/learner.cpp src/registry.cpp src/knn.cpp src/tree.cpp src/poly.cpp src/svr.cpp src/smo.cpp src/parallel.cpp src/gpr.cpp src/gmm.cpp
          src/model_file.cpp
  DEPS Eigen3::Eigen gaitsweep::spline
  PRIVATE_DEPS Threads::Threads gaitsweep::proto gaitsweep::identity)
# The solver's reductions are `omp simd` loops (vectorized; no OpenMP runtime).
set_source_files_properties(src/smo.cpp PROPERTIES COMPILE_OPTIONS -fopenmp-simd)
