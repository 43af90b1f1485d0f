// polish_gait MODEL KS KT: a prediction polished into a dense-feasible optimum.
#include <cstdio>
#include <cstdlib>

#include <gaitsweep/polish/polish.hpp>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s MODEL KS KT\n", argv[0]);
    return 2;
  }
  const auto model = gaitsweep::learn::Predictor::load(argv[1]);
  const gaitsweep::polish::Polisher polisher(model);
  const gaitsweep::polish::PolishResult r = polisher.polish({std::atof(argv[2]), std::atof(argv[3])});
  std::printf("%s cost %.9g max_violation_dense %.3g iterations %d\n", r.status.c_str(), r.cost,
              r.max_violation_dense, r.polish_iterations);
  return r.success ? 0 : 3;
}
