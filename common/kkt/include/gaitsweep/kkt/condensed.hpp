#pragma once
// A sparse symmetric indefinite solver for interior-point KKT systems whose unknowns are few
// (the gait NLP: 178 variables) but whose rows are many (about 1,100 inequality rows, each
// with its slack). It eliminates the 1×1 and 2×2 pivots that the structure offers (a slack,
// a slack with its row's multiplier, a multiplier alone) and factors what remains, the
// variables and the rows whose pivots fail the threshold test, as one dense matrix with
// Bunch–Kaufman (LAPACK dsytrf). The inertia is the sum of the pivots' and the dense part's.
//
// The factor lives in caller-owned arrays of doubles and ints, so it can sit behind the
// MA27 interface that Ipopt loads at run time (see ma27.cpp): analyse() fixes the pivot
// blocks from the sparsity pattern, factorize() accepts or delays them by their values and
// writes the factor, solve() reads it.
#include <cstdint>
#include <vector>

namespace gaitsweep::kkt {

/// The pivot blocks that the pattern offers, from analyse(). role[i]: kDense (factored with
/// the dense remainder), kSingle (a 1×1 pivot) or the index of its partner in a 2×2 pivot.
struct Analysis {
  static constexpr int kDense = -2;
  static constexpr int kSingle = -1;
  std::vector<int> role;
  std::int64_t doubles = 0;  //!< storage the factor needs if every block is accepted
  std::int64_t ints = 0;
};

/// A triplet matrix: entry k at (row[k] − base, col[k] − base). (i, j) and (j, i) are one
/// entry of the symmetric matrix; duplicates are summed (as MA27 reads its input).
struct Triplets {
  int n = 0;
  std::int64_t nz = 0;
  const int* row = nullptr;
  const int* col = nullptr;
  int base = 0;  //!< 1 for Fortran indices
};

/// Greedy, by increasing degree: an index becomes a 1×1 pivot unless a neighbour already is
/// a pivot, or a 2×2 pivot with the one neighbour that is a 1×1 pivot; indices with more than
/// `max_degree` neighbours stay dense. Every pivot block's neighbours are then dense.
/// Throws std::invalid_argument on an index out of range.
Analysis analyse(const Triplets& pattern, int max_degree = 64);

/// Caller-owned storage of a factor.
struct Storage {
  double* a = nullptr;
  std::int64_t la = 0;
  int* iw = nullptr;
  std::int64_t liw = 0;
};

struct FactorResult {
  enum Status { kOk, kSingular, kNeedDoubles, kNeedInts };
  Status status = kOk;
  int negative = 0;        //!< negative eigenvalues
  int rank = 0;            //!< n less the zero pivots (kSingular)
  int dense = 0;           //!< order of the dense remainder
  int delayed = 0;         //!< pivot blocks whose values failed the threshold test
  std::int64_t need = 0;   //!< storage asked for (kNeedDoubles, kNeedInts)
};

/// Factors the matrix with the given values (indexed as the pattern). A pivot block is kept
/// when its growth factor is at most 1/pivtol (Duff–Reid's test); otherwise its indices join
/// the dense remainder (a 2×2 block may keep one of its indices as a 1×1 pivot).
/// `role`: Analysis::role (n entries).
FactorResult factorize(const Triplets& pattern, const double* values, const int* role, double pivtol,
                       const Storage& out);

/// Overwrites rhs (n) with the solution, from the factor in `in`. work: at least n doubles.
void solve(const Storage& in, double* rhs, double* work);

}  // namespace gaitsweep::kkt
