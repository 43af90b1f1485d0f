// predict_gait MODEL KS KT: the predicted spline parameters of a gait, one per line.
#include <cstdio>
#include <cstdlib>

#include <gaitsweep/predictor.hpp>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s MODEL KS KT\n", argv[0]);
    return 2;
  }
  try {
    const auto model = gaitsweep::learn::Predictor::load(argv[1]);
    Eigen::VectorXd x(model.outputs()), p(model.pDim());
    model.predict({std::atof(argv[2]), std::atof(argv[3])}, x, p);
    std::printf("gaitsweep %s, %s, %d spline parameters\n", gaitsweep::version(), model.info().spec.c_str(),
                model.pDim());
    for (int i = 0; i < p.size(); ++i) std::printf("%.17g\n", p[i]);
  } catch (const gaitsweep::learn::ModelFileError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
