#include "gaitsweep/kkt/condensed.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <stdexcept>
#include <string>

extern "C" {
// LAPACK, Bunch–Kaufman: the trailing arguments are the hidden lengths of the character ones.
void dsytrf_(const char* uplo, const int* n, double* a, const int* lda, int* ipiv, double* work, const int* lwork,
             int* info, std::size_t uplo_length);
void dsytrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda, const int* ipiv,
             double* b, const int* ldb, int* info, std::size_t uplo_length);
}

namespace gaitsweep::kkt {
namespace {

constexpr int kMagic = 0x6b6b74;  // "kkt": the ints of a factor start with it
constexpr int kHeader = 6;        // magic, n, dense order, pivot blocks, 2 spare
// A pivot block's first int: its order (1 or 2), with these flags for rows of R that are zero.
constexpr int kOrderMask = 3, kZeroFirstRow = 4, kZeroSecondRow = 8;

/// The merged pattern of a triplet matrix: rows of distinct neighbours (both triangles) and,
/// per triplet, the slots its value is added to.
struct Pattern {
  int n = -1, base = 0;
  std::uint64_t generation = 0;     // distinguishes the patterns merged on one thread
  std::vector<int> row_in, col_in;  // the triplets it was built from
  std::vector<std::int64_t> start;
  std::vector<int> col;
  std::vector<std::int64_t> slot_ij, slot_ji;  // slot_ij = −1 − i: a diagonal entry of row i

  bool matches(const Triplets& t) const {
    return n == t.n && base == t.base && static_cast<std::int64_t>(row_in.size()) == t.nz &&
           std::equal(row_in.begin(), row_in.end(), t.row) && std::equal(col_in.begin(), col_in.end(), t.col);
  }
};

void checkIndices(const Triplets& t) {
  for (std::int64_t k = 0; k < t.nz; ++k) {
    const int i = t.row[k] - t.base, j = t.col[k] - t.base;
    if (i < 0 || i >= t.n || j < 0 || j >= t.n)
      throw std::invalid_argument("kkt: entry " + std::to_string(k) + " at (" + std::to_string(t.row[k]) + ", " +
                                  std::to_string(t.col[k]) + ") is outside a matrix of order " +
                                  std::to_string(t.n));
  }
}

/// Merges the triplets into rows; duplicates and (i, j) with (j, i) share a slot.
Pattern buildPattern(const Triplets& t) {
  checkIndices(t);
  const int n = t.n;
  Pattern p;
  p.n = n;
  p.base = t.base;
  p.row_in.assign(t.row, t.row + t.nz);
  p.col_in.assign(t.col, t.col + t.nz);
  p.start.assign(n + 1, 0);
  for (std::int64_t k = 0; k < t.nz; ++k) {
    const int i = t.row[k] - t.base, j = t.col[k] - t.base;
    if (i == j) continue;
    ++p.start[i + 1];
    ++p.start[j + 1];
  }
  std::partial_sum(p.start.begin(), p.start.end(), p.start.begin());
  std::vector<int> col(static_cast<std::size_t>(p.start[n]));
  std::vector<std::int64_t> fill(p.start.begin(), p.start.end() - 1);
  p.slot_ij.resize(static_cast<std::size_t>(t.nz));
  p.slot_ji.resize(static_cast<std::size_t>(t.nz));
  for (std::int64_t k = 0; k < t.nz; ++k) {
    const int i = t.row[k] - t.base, j = t.col[k] - t.base;
    if (i == j) {
      p.slot_ij[k] = -1 - i;
      continue;
    }
    p.slot_ij[k] = fill[i];
    p.slot_ji[k] = fill[j];
    col[fill[i]++] = j;
    col[fill[j]++] = i;
  }
  // Duplicates merged in place, row by row (`where` maps a column to its slot in the row);
  // `moved` maps each unmerged slot to its merged one.
  std::vector<std::int64_t> where(n, -1), moved(col.size());
  std::int64_t out = 0, begin = 0;
  for (int i = 0; i < n; ++i) {
    const std::int64_t end = p.start[i + 1];
    const std::int64_t row_begin = out;
    for (std::int64_t k = begin; k < end; ++k) {
      const int j = col[k];
      if (where[j] < row_begin) {
        where[j] = out;
        col[out++] = j;
      }
      moved[k] = where[j];
    }
    begin = end;
    p.start[i + 1] = out;
  }
  col.resize(out);
  p.col = std::move(col);
  for (std::int64_t k = 0; k < t.nz; ++k)
    if (p.slot_ij[k] >= 0) {
      p.slot_ij[k] = moved[p.slot_ij[k]];
      p.slot_ji[k] = moved[p.slot_ji[k]];
    }
  return p;
}

/// Ipopt factors one pattern again and again: the last one merged on this thread is kept
/// (compared entry by entry with the triplets before it is used).
const Pattern& patternOf(const Triplets& t) {
  thread_local Pattern cached;
  thread_local std::uint64_t generations = 0;
  if (!cached.matches(t)) {
    cached = buildPattern(t);
    cached.generation = ++generations;
  }
  return cached;
}

/// The matrix as rows of distinct neighbours (both triangles), with the diagonal apart.
struct Rows {
  const Pattern& pattern;
  const std::vector<std::int64_t>& start;
  const std::vector<int>& col;
  const std::vector<double>& value;
  const std::vector<double>& diagonal;

  int size(int i) const { return static_cast<int>(start[i + 1] - start[i]); }
};

/// The rows of the pattern; with values, the entries summed into their slots (buffers kept
/// per thread: Ipopt factors matrices of one size again and again).
Rows mergeRows(const Triplets& t, const double* values) {
  const Pattern& p = patternOf(t);
  thread_local std::vector<double> value, diagonal;
  if (values) {
    value.assign(p.col.size(), 0.0);
    diagonal.assign(t.n, 0.0);
    for (std::int64_t k = 0; k < t.nz; ++k) {
      const std::int64_t a = p.slot_ij[k];
      if (a < 0) {
        diagonal[-1 - a] += values[k];
      } else {
        value[a] += values[k];
        value[p.slot_ji[k]] += values[k];
      }
    }
  }
  return Rows{p, p.start, p.col, value, diagonal};
}

/// The largest |entry| of row i off the diagonal, leaving column `skip` out.
double offMax(const Rows& r, int i, int skip) {
  double m = 0.0;
  for (std::int64_t k = r.start[i]; k < r.start[i + 1]; ++k)
    if (r.col[k] != skip) m = std::max(m, std::abs(r.value[k]));
  return m;
}

double entry(const Rows& r, int i, int j) {
  for (std::int64_t k = r.start[i]; k < r.start[i + 1]; ++k)
    if (r.col[k] == j) return r.value[k];
  return 0.0;
}

/// A 1×1 pivot d against the largest entry `off` beside it in its row: |d| / off if it
/// passes the threshold test |d| ≥ pivtol · off, else −1.
double pivotRatio(double d, double off, double pivtol) {
  if (d == 0.0 || !std::isfinite(d) || std::abs(d) < pivtol * off) return -1.0;
  return std::abs(d) / std::max(off, 1e-300);
}

/// A pivot block as accepted: one or two indices.
struct Block {
  int first, second;  // second = -1 for a 1×1 pivot
};

}  // namespace

Analysis analyse(const Triplets& t, int max_degree) {
  if (t.n < 0 || t.nz < 0) throw std::invalid_argument("kkt: negative order or entry count");
  const Rows r = mergeRows(t, nullptr);
  const int n = t.n;
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&r](int a, int b) { return r.size(a) < r.size(b); });
  Analysis a;
  a.role.assign(n, Analysis::kDense);
  for (const int i : order) {
    if (r.size(i) > max_degree) break;  // sorted: every later index has more neighbours
    int pivots = 0, neighbour = -1;
    for (std::int64_t k = r.start[i]; k < r.start[i + 1] && pivots < 2; ++k)
      if (a.role[r.col[k]] != Analysis::kDense) {
        ++pivots;
        neighbour = r.col[k];
      }
    if (pivots == 0) {
      a.role[i] = Analysis::kSingle;
    } else if (pivots == 1 && a.role[neighbour] == Analysis::kSingle) {
      a.role[i] = neighbour;
      a.role[neighbour] = i;
    }
  }
  // Storage if every block is accepted; a delayed block moves its indices to the dense part.
  std::int64_t dense = 0, doubles = 0, ints = kHeader + 2 * static_cast<std::int64_t>(n);
  for (int i = 0; i < n; ++i) {
    const int role = a.role[i];
    if (role == Analysis::kDense) {
      ++dense;
    } else if (role == Analysis::kSingle) {
      doubles += 3 + r.size(i);
      ints += 4 + r.size(i);
    } else if (role > i) {
      const std::int64_t neighbours = r.size(i) + r.size(role) - 2;  // at most
      doubles += 3 + 2 * neighbours;
      ints += 4 + neighbours;
    }
  }
  a.doubles = dense * dense + doubles;
  a.ints = ints;
  return a;
}

namespace {

/// What the accepted blocks fix, apart from the values: the dense part's indices, each
/// block's dense neighbours and where their entries sit in the merged rows, the groups of
/// consecutive blocks that share their neighbours, and the factor's ints. Ipopt's systems
/// keep one pattern and, mostly, the same accepted blocks from one factorization to the
/// next, so the last plan is kept per thread and rebuilt only when either changes.
struct Plan {
  std::uint64_t generation = 0;   // of the pattern it was made for
  std::vector<int> role;          // the analysis it was made for
  std::vector<char> dense;        // its accepted blocks: every index not dense is in one
  int blocks = 0;                 // pivot blocks, in the order of their first index
  std::vector<int> dense_index;   // dense position → index
  std::vector<std::int64_t> dense_slot;  // the dense part's own off-diagonal entries: merged slot ...
  std::vector<std::int64_t> dense_at;    // ... and its place in S (lower triangle, column-major)
  std::vector<char> new_group;    // per block: its neighbours differ from the previous block's
  std::vector<std::int64_t> gather_begin;  // per block row (2 per block): into gather_*
  std::vector<std::int64_t> gather_slot;   // merged slot of an entry of R ...
  std::vector<int> gather_local;           // ... and its column in R
  std::vector<int> ints;          // the factor's ints after the header and the pivots: per block
                                  // its order, indices, neighbour count and their dense positions
  std::int64_t doubles = 0;       // storage of the factor
  std::int64_t total_ints = 0;
  int lwork = 0;                  // dsytrf's workspace for the dense order

  bool fits(const Pattern& p, const int* r, const std::vector<char>& d) const {
    return generation == p.generation && dense == d && std::equal(role.begin(), role.end(), r);
  }
};

Plan makePlan(const Rows& r, const int* role, const std::vector<char>& dense, std::vector<Block> blocks) {
  const int n = static_cast<int>(dense.size());
  Plan plan;
  plan.generation = r.pattern.generation;
  plan.role.assign(role, role + n);
  plan.dense = dense;
  std::sort(blocks.begin(), blocks.end(), [](const Block& x, const Block& y) { return x.first < y.first; });
  std::vector<int> position(n, -1);
  for (int i = 0; i < n; ++i)
    if (dense[i]) {
      position[i] = static_cast<int>(plan.dense_index.size());
      plan.dense_index.push_back(i);
    }
  const int nd = static_cast<int>(plan.dense_index.size());
  const std::size_t ld = static_cast<std::size_t>(nd);
  for (int p = 0; p < nd; ++p) {
    const int i = plan.dense_index[p];
    for (std::int64_t k = r.start[i]; k < r.start[i + 1]; ++k) {
      const int q = position[r.col[k]];
      if (q >= 0 && q < p) {
        plan.dense_slot.push_back(k);
        plan.dense_at.push_back(static_cast<std::int64_t>(p) + static_cast<std::int64_t>(q) * nd);
      }
    }
  }
  std::int64_t doubles = static_cast<std::int64_t>(ld * ld), ints = kHeader + 2 * static_cast<std::int64_t>(nd);
  std::vector<int> seen(n, -1), local(n, -1), nb, previous;
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    const Block& B = blocks[b];
    nb.clear();
    for (const int m : {B.first, B.second}) {
      if (m < 0) continue;
      for (std::int64_t k = r.start[m]; k < r.start[m + 1]; ++k) {
        const int j = r.col[k];
        if (j == B.first || j == B.second || seen[j] == static_cast<int>(b)) continue;
        seen[j] = static_cast<int>(b);
        nb.push_back(j);
      }
    }
    std::sort(nb.begin(), nb.end(), [&position](int x, int y) { return position[x] < position[y]; });
    const int count = static_cast<int>(nb.size());
    for (int l = 0; l < count; ++l) local[nb[l]] = l;
    for (const int m : {B.first, B.second}) {
      plan.gather_begin.push_back(static_cast<std::int64_t>(plan.gather_slot.size()));
      if (m < 0) continue;
      for (std::int64_t k = r.start[m]; k < r.start[m + 1]; ++k) {
        const int j = r.col[k];
        if (local[j] >= 0 && j != B.first && j != B.second) {
          plan.gather_slot.push_back(k);
          plan.gather_local.push_back(local[j]);
        }
      }
    }
    for (int l = 0; l < count; ++l) local[nb[l]] = -1;
    plan.new_group.push_back(nb != previous);
    plan.ints.insert(plan.ints.end(), {B.second < 0 ? 1 : 2, B.first, B.second, count});
    for (int l = 0; l < count; ++l) plan.ints.push_back(position[nb[l]]);
    doubles += 3 + (B.second < 0 ? 1 : 2) * static_cast<std::int64_t>(count);
    ints += 4 + count;
    std::swap(previous, nb);
  }
  plan.gather_begin.push_back(static_cast<std::int64_t>(plan.gather_slot.size()));
  plan.blocks = static_cast<int>(blocks.size());
  plan.doubles = doubles;
  plan.total_ints = ints;
  if (nd > 0) {
    int info = 0, lwork = -1;
    double query = 0.0;
    double unused = 0.0;  // a workspace query reads neither the matrix nor the pivots
    int unused_pivot = 0;
    dsytrf_("L", &nd, &unused, &nd, &unused_pivot, &query, &lwork, &info, 1);
    plan.lwork = std::max(1, static_cast<int>(query));
  }
  return plan;
}

}  // namespace

FactorResult factorize(const Triplets& t, const double* values, const int* role, double pivtol, const Storage& out) {
  const int n = t.n;
  // Every value is read here, before anything is written: `values` may be `out.a`.
  const Rows r = mergeRows(t, values);
  FactorResult result;

  // Accept or delay the pivot blocks by Duff–Reid's test: the growth |B⁻¹| m ≤ 1/pivtol,
  // m the largest entries of the block's rows outside it.
  thread_local std::vector<char> dense;
  thread_local std::vector<Block> blocks;
  dense.assign(n, 0);
  blocks.clear();
  for (int i = 0; i < n; ++i) {
    const int partner = role[i];
    if (partner == Analysis::kDense) {
      dense[i] = 1;
    } else if (partner == Analysis::kSingle) {
      if (pivotRatio(r.diagonal[i], offMax(r, i, -1), pivtol) >= 0.0) {
        blocks.push_back({i, -1});
      } else {
        dense[i] = 1;
        ++result.delayed;
      }
    } else if (partner > i) {
      const double a = r.diagonal[i], c = r.diagonal[partner], b = entry(r, i, partner);
      const double m0 = offMax(r, i, partner), m1 = offMax(r, partner, i);
      const double det = a * c - b * b;
      bool ok = det != 0.0 && std::isfinite(det);
      if (ok) {
        const double g0 = (std::abs(c) * m0 + std::abs(b) * m1) / std::abs(det);
        const double g1 = (std::abs(b) * m0 + std::abs(a) * m1) / std::abs(det);
        ok = g0 * pivtol <= 1.0 && g1 * pivtol <= 1.0;
      }
      if (ok) {
        blocks.push_back({i, partner});
        continue;
      }
      ++result.delayed;
      // One of the two may still be a 1×1 pivot (its partner then is a dense neighbour).
      const double ri = pivotRatio(a, std::max(m0, std::abs(b)), pivtol);
      const double rp = pivotRatio(c, std::max(m1, std::abs(b)), pivtol);
      if (ri < 0.0 && rp < 0.0) {
        dense[i] = dense[partner] = 1;
      } else if (ri >= rp) {
        blocks.push_back({i, -1});
        dense[partner] = 1;
      } else {
        blocks.push_back({partner, -1});
        dense[i] = 1;
      }
    }
  }
  thread_local Plan plan;
  if (!plan.fits(r.pattern, role, dense)) plan = makePlan(r, role, dense, blocks);
  const int nd = static_cast<int>(plan.dense_index.size());
  result.dense = nd;
  if (plan.total_ints > out.liw) {
    result.status = FactorResult::kNeedInts;
    result.need = plan.total_ints;
    return result;
  }
  if (plan.doubles > out.la) {
    result.status = FactorResult::kNeedDoubles;
    result.need = plan.doubles;
    return result;
  }

  int* iw = out.iw;
  iw[0] = kMagic;
  iw[1] = n;
  iw[2] = nd;
  iw[3] = plan.blocks;
  iw[4] = iw[5] = 0;
  std::copy(plan.dense_index.begin(), plan.dense_index.end(), iw + kHeader);
  int* ipiv = iw + kHeader + nd;
  std::copy(plan.ints.begin(), plan.ints.end(), ipiv + nd);

  // The dense part: its own entries (lower triangle, column-major) ...
  double* S = out.a;
  const std::size_t ld = static_cast<std::size_t>(nd);
  std::fill(S, S + ld * ld, 0.0);
  for (int p = 0; p < nd; ++p) S[p + p * ld] = r.diagonal[plan.dense_index[p]];
  for (std::size_t e = 0; e < plan.dense_slot.size(); ++e) S[plan.dense_at[e]] = r.value[plan.dense_slot[e]];
  // ... less each pivot block's Schur complement Rᵀ B⁻¹ R. Consecutive blocks with the same
  // dense neighbours (the rows of one collocation knot) are summed in a small dense matrix
  // first and scattered into S once.
  double* block_doubles = S + ld * ld;
  thread_local std::vector<double> T, M;
  const int* group = nullptr;  // the dense positions of the current group's neighbours
  int group_size = 0;
  const auto flush = [&]() {
    for (int l2 = 0; l2 < group_size; ++l2) {
      double* column = S + static_cast<std::size_t>(group[l2]) * ld;
      const double* m = M.data() + static_cast<std::size_t>(l2) * group_size;
      for (int l1 = l2; l1 < group_size; ++l1) column[group[l1]] -= m[l1];
    }
    group_size = 0;
  };
  int* block_ints = ipiv + nd;
  for (int b = 0; b < plan.blocks; ++b) {
    const Block B{block_ints[1], block_ints[2]};
    const int k = block_ints[0], count = block_ints[3];
    double* binv = block_doubles;
    double* R = block_doubles + 3;
    std::fill(R, R + static_cast<std::size_t>(k) * count, 0.0);
    bool row_used[2] = {false, false};
    for (int row = 0; row < k; ++row) {
      double* Rr = R + static_cast<std::size_t>(row) * count;
      for (std::int64_t e = plan.gather_begin[2 * b + row]; e < plan.gather_begin[2 * b + row + 1]; ++e) {
        const double v = r.value[plan.gather_slot[e]];
        Rr[plan.gather_local[e]] = v;
        row_used[row] = row_used[row] || v != 0.0;
      }
    }
    if (k == 1) {
      const double a = r.diagonal[B.first];
      binv[0] = 1.0 / a;
      binv[1] = binv[2] = 0.0;
      result.negative += a < 0.0;
    } else {
      const double a = r.diagonal[B.first], c = r.diagonal[B.second], off = entry(r, B.first, B.second);
      const double det = a * c - off * off;
      binv[0] = c / det;
      binv[1] = -off / det;
      binv[2] = a / det;
      result.negative += det < 0.0 ? 1 : (a + c < 0.0 ? 2 : 0);
    }
    // T = B⁻¹ R; the block adds Rᵀ T (rows of R that are zero, such as a slack's, skipped).
    T.resize(static_cast<std::size_t>(k) * count);
    for (int l = 0; l < count; ++l) {
      if (k == 1) {
        T[l] = binv[0] * R[l];
      } else {
        T[l] = binv[0] * R[l] + binv[1] * R[count + l];
        T[count + l] = binv[1] * R[l] + binv[2] * R[count + l];
      }
    }
    if (plan.new_group[b]) {
      flush();
      group = block_ints + 4;
      group_size = count;
      M.assign(static_cast<std::size_t>(count) * count, 0.0);
    }
    for (int row = 0; row < k; ++row) {
      if (!row_used[row]) continue;
      const double* Rr = R + static_cast<std::size_t>(row) * count;
      const double* Tr = T.data() + static_cast<std::size_t>(row) * count;
      for (int l2 = 0; l2 < count; ++l2) {
        const double t = Tr[l2];
        if (t == 0.0) continue;
        double* m = M.data() + static_cast<std::size_t>(l2) * count;
        for (int l1 = l2; l1 < count; ++l1) m[l1] += Rr[l1] * t;
      }
    }
    // The solve skips the rows of R that are zero (a slack's: its only neighbour is its row's
    // multiplier, inside the block).
    block_ints[0] = k | (row_used[0] ? 0 : kZeroFirstRow) | (k == 2 && !row_used[1] ? kZeroSecondRow : 0);
    block_ints += 4 + count;
    block_doubles += 3 + static_cast<std::size_t>(k) * count;
  }
  flush();

  int zeros = 0;
  if (nd > 0) {
    int info = 0, lwork = plan.lwork;
    thread_local std::vector<double> work;
    work.resize(static_cast<std::size_t>(lwork));
    dsytrf_("L", &nd, S, &nd, ipiv, work.data(), &lwork, &info, 1);
    if (info < 0) throw std::logic_error("kkt: dsytrf rejected argument " + std::to_string(-info));
    // The inertia of D: a 1×1 block by its sign, a 2×2 block by its determinant.
    for (int p = 0; p < nd;) {
      const double a = S[p + p * ld];
      if (ipiv[p] > 0 || p + 1 == nd) {
        zeros += a == 0.0 || !std::isfinite(a);
        result.negative += a < 0.0;
        ++p;
      } else {
        const double b = S[p + 1 + p * ld], c = S[p + 1 + (p + 1) * ld];
        const double det = a * c - b * b;
        zeros += det == 0.0 || !std::isfinite(det);
        result.negative += det < 0.0 ? 1 : (a < 0.0 ? 2 : 0);
        p += 2;
      }
    }
  }
  result.rank = n - zeros;
  if (zeros > 0) result.status = FactorResult::kSingular;
  return result;
}

void solve(const Storage& in, double* rhs, double* work) {
  const int* iw = in.iw;
  if (iw[0] != kMagic) throw std::logic_error("kkt: solve without a factor");
  const int nd = iw[2], nb = iw[3];
  const int* dense_index = iw + kHeader;
  const int* ipiv = dense_index + nd;
  const std::size_t ld = static_cast<std::size_t>(nd);
  const double* S = in.a;
  for (int p = 0; p < nd; ++p) work[p] = rhs[dense_index[p]];
  // Forward: the dense right-hand side less Rᵀ B⁻¹ b_E.
  const int* bi = ipiv + nd;
  const double* bd = S + ld * ld;
  for (int b = 0; b < nb; ++b) {
    const int k = bi[0] & kOrderMask, count = bi[3];
    const bool first = !(bi[0] & kZeroFirstRow), second = k == 2 && !(bi[0] & kZeroSecondRow);
    const int* pos = bi + 4;
    const double* R = bd + 3;
    const double r0 = rhs[bi[1]], r1 = k == 2 ? rhs[bi[2]] : 0.0;
    const double y0 = bd[0] * r0 + bd[1] * r1, y1 = bd[1] * r0 + bd[2] * r1;
    if (first)
      for (int l = 0; l < count; ++l) work[pos[l]] -= R[l] * y0;
    if (second)
      for (int l = 0; l < count; ++l) work[pos[l]] -= R[count + l] * y1;
    bi += 4 + count;
    bd += 3 + static_cast<std::size_t>(k) * count;
  }
  if (nd > 0) {
    const int one = 1;
    int info = 0;
    dsytrs_("L", &nd, &one, S, &nd, ipiv, work, &nd, &info, 1);
  }
  // Back: each block from its own rows less R x_D.
  bi = ipiv + nd;
  bd = S + ld * ld;
  for (int b = 0; b < nb; ++b) {
    const int k = bi[0] & kOrderMask, count = bi[3];
    const bool first = !(bi[0] & kZeroFirstRow), second = k == 2 && !(bi[0] & kZeroSecondRow);
    const int* pos = bi + 4;
    const double* R = bd + 3;
    double r0 = rhs[bi[1]], r1 = k == 2 ? rhs[bi[2]] : 0.0;
    if (first)
      for (int l = 0; l < count; ++l) r0 -= R[l] * work[pos[l]];
    if (second)
      for (int l = 0; l < count; ++l) r1 -= R[count + l] * work[pos[l]];
    rhs[bi[1]] = bd[0] * r0 + bd[1] * r1;
    if (k == 2) rhs[bi[2]] = bd[1] * r0 + bd[2] * r1;
    bi += 4 + count;
    bd += 3 + static_cast<std::size_t>(k) * count;
  }
  for (int p = 0; p < nd; ++p) rhs[dense_index[p]] = work[p];
}

}  // namespace gaitsweep::kkt
