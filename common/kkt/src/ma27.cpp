// The condensed KKT solver behind the MA27 calling convention (MA27ID, MA27AD, MA27BD,
// MA27CD: Fortran names, every argument by pointer, indices from 1), which Ipopt's
// linear-solver loader looks up in a library named libhsl.so: with this library loaded,
// Ipopt's `linear_solver ma27` runs gaitsweep::kkt. No HSL code is involved; only the
// interface is MA27's.
//
// MA27AD's IKEEP keeps the pivot roles (N entries), MA27BD writes the factor into A and IW
// and asks for more of either by INFO(1) = −4 / −3 with the size in INFO(2), reports the
// negative eigenvalues in INFO(15) and a singular matrix as INFO(1) = 3 with its rank in
// INFO(2); MAXFRT is N so that MA27CD's W holds the dense right-hand side.
#include <algorithm>
#include <climits>
#include <cstdint>

#include "gaitsweep/kkt/condensed.hpp"
#include "gaitsweep/kkt/ma27.hpp"

namespace {

int clampInt(std::int64_t v) { return static_cast<int>(std::min<std::int64_t>(v, INT_MAX)); }

}  // namespace

extern "C" {

__attribute__((visibility("default"))) int gaitsweep_kkt_ma27_available() { return 1; }

__attribute__((visibility("default"))) void ma27id_(int* icntl, double* cntl) {
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
  cntl[0] = 0.1;  // the pivot threshold; Ipopt sets its own (ma27_pivtol) before each factorization
}

__attribute__((visibility("default"))) void ma27ad_(int* n, int* nz, const int* irn, const int* icn, int*, int*,
                                                    int* ikeep, int*, int* nsteps, int*, int*, double*, int* info,
                                                    double* ops) {
  std::fill(info, info + 20, 0);
  *ops = 0.0;
  *nsteps = 1;
  try {
    const gaitsweep::kkt::Analysis a = gaitsweep::kkt::analyse({*n, *nz, irn, icn, 1});
    std::copy(a.role.begin(), a.role.end(), ikeep);
    info[4] = clampInt(std::max<std::int64_t>(a.doubles, 1));
    info[5] = clampInt(a.ints);
  } catch (...) {
    info[0] = -1;  // an index outside 1..N (Ipopt stops on any non-zero flag)
  }
}

__attribute__((visibility("default"))) void ma27bd_(int* n, int* nz, const int* irn, const int* icn, double* a,
                                                    int* la, int* iw, int* liw, int* ikeep, int*, int* maxfrt, int*,
                                                    int*, double* cntl, int* info) {
  std::fill(info, info + 20, 0);
  *maxfrt = std::max(*n, 1);
  try {
    const gaitsweep::kkt::FactorResult r =
        gaitsweep::kkt::factorize({*n, *nz, irn, icn, 1}, a, ikeep, cntl[0], {a, *la, iw, *liw});
    switch (r.status) {
      case gaitsweep::kkt::FactorResult::kOk: break;
      case gaitsweep::kkt::FactorResult::kSingular:
        info[0] = 3;
        info[1] = r.rank;
        break;
      case gaitsweep::kkt::FactorResult::kNeedInts:
        info[0] = -3;
        info[1] = clampInt(r.need);
        break;
      case gaitsweep::kkt::FactorResult::kNeedDoubles:
        info[0] = -4;
        info[1] = clampInt(r.need);
        break;
    }
    info[14] = r.negative;
  } catch (...) {
    info[0] = -1;
  }
}

__attribute__((visibility("default"))) void ma27cd_(int*, double* a, int* la, int* iw, int* liw, double* w, int*,
                                                    double* rhs, int*, int*, int*, double*) {
  try {
    gaitsweep::kkt::solve({a, *la, iw, *liw}, rhs, w);
  } catch (...) {
    // MA27CD has no status; an unfactored matrix leaves the right-hand side as it was.
  }
}

}  // extern "C"
