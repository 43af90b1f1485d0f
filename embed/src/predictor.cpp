#include "gaitsweep/predictor.hpp"

namespace gaitsweep {

const char* version() { return GAITSWEEP_VERSION; }

}  // namespace gaitsweep
