#include "gaitsweep/gait/problem.hpp"
#include "gaitsweep/gait/trajectory.hpp"

#include <algorithm>
#include <fstream>
#include <cmath>
#include <map>
#include <memory>
#include <tuple>
#include <optional>
#include <stdexcept>

#include <Eigen/SparseCore>

#include "blocks.hpp"

namespace gaitsweep::gait {
namespace {


std::vector<Knot> uniformKnots(double kt, double rp, int n_single, int n_double,
                               int planted_every) {
  std::vector<Knot> knots;
  const double t_switch = rp * kt;
  const double hs = t_switch / n_single, hd = (kt - t_switch) / n_double;
  for (int i = 0; i <= n_single; ++i) {
    Knot k;
    k.t = i == n_single ? t_switch : i * hs;
    k.s = k.t / kt;
    k.phase = model::Phase::kSingleSupport;
    k.weight = (i == 0 || i == n_single ? 0.5 : 1.0) * hs;
    k.liftoff = i == 0;
    knots.push_back(k);
  }
  for (int i = 0; i <= n_double; ++i) {
    Knot k;
    k.t = i == n_double ? kt : t_switch + i * hd;
    k.s = i == n_double ? 1.0 : k.t / kt;
    k.u = static_cast<double>(i) / n_double;
    k.phase = model::Phase::kDoubleSupport;
    k.weight = (i == 0 || i == n_double ? 0.5 : 1.0) * hd;
    k.constrained = i < n_double;
    k.planted = k.constrained && i % planted_every == 0;
    knots.push_back(k);
  }
  return knots;
}

void checkTask(const Task& task) {
  if (!(task.ks_m >= kKsMin && task.ks_m <= kKsMax))
    throw std::invalid_argument("task ks = " + std::to_string(task.ks_m) +
                                " m is out of range; allowed [0, 1.5] m");
  if (!(task.kt_s >= kKtMin && task.kt_s <= kKtMax))
    throw std::invalid_argument("task kt = " + std::to_string(task.kt_s) +
                                " s is out of range; allowed [0.3, 2.0] s");
}

}  // namespace

struct GaitProblem::KnotLayout {
  spline::BasisRow basis;                //!< spline basis at the knot (orders 0..2)
  std::array<double, 3> time_scale{};    //!< 1, 1/k_t, 1/k_t²
  /// x indices the knot's rows depend on (sorted); shared like pmap
  std::shared_ptr<const std::vector<int>> support_indices;
  const std::vector<int>& support() const { return *support_indices; }
  /// For joint j and basis function b (index j·(d+1) + b): (position in support, P entry).
  /// Shared by the knots of one spline interval and phase (built once, read only).
  std::shared_ptr<const std::vector<std::vector<std::pair<int, double>>>> pmap;
  std::vector<std::pair<int, double>> lambda_map;  //!< (position in support, N_m(u))
  int row_begin = 0;
  int rows = 0;
  int jac_begin = 0;
  std::vector<int> block_rows;
  std::vector<double> row_scale;  //!< factor applied to each row for Ipopt
  /// Local inputs = B · x[support] (constant): the non-zeros of B, (position in support,
  /// value), row r in [B_begin[r], B_begin[r + 1]).
  std::vector<std::pair<int, double>> B_entries;
  std::array<int, kLocalInputs + 1> B_begin{};
  struct Row {
    const std::pair<int, double>* first;
    const std::pair<int, double>* last;
    const std::pair<int, double>* begin() const { return first; }
    const std::pair<int, double>* end() const { return last; }
  };
  Row bRow(int r) const { return {B_entries.data() + B_begin[r], B_entries.data() + B_begin[r + 1]}; }
  /// Per row: the positions in `support` of its Jacobian entries (shared per joint mask).
  std::vector<const std::vector<int>*> row_columns;
  /// Shared like pmap; filled as the rows' masks appear (its nodes never move).
  std::shared_ptr<std::map<unsigned, std::vector<int>>> columns_by_mask;
};

GaitProblem::GaitProblem(const model::Model& model, const spline::SplineTrajectory& traj,
                         const spline::CyclicSubspace& cyclic, const ProblemOptions& options,
                         Task task, Cost cost)
    : model_(model), traj_(traj), cyclic_(cyclic), options_(options), task_(task), cost_(cost),
      phases_(options.single_support_ratio, options.split == Split::kLeastSquares, options.load_share_points) {
  checkTask(task);
  build(uniformKnots(task.kt_s, options.single_support_ratio, options.collocation_single,
                     options.collocation_double, options.planted_every));
}

GaitProblem::GaitProblem(const model::Model& model, const spline::SplineTrajectory& traj,
                         const spline::CyclicSubspace& cyclic, const ProblemOptions& options,
                         Task task, Cost cost, double dt)
    : model_(model), traj_(traj), cyclic_(cyclic), options_(options), task_(task), cost_(cost),
      phases_(options.single_support_ratio, options.split == Split::kLeastSquares, options.load_share_points) {
  checkTask(task);
  const double ts = options.single_support_ratio * task.kt_s;
  const int ns = std::max(1, static_cast<int>(std::ceil(ts / dt - 1e-9)));
  const int nd = std::max(1, static_cast<int>(std::ceil((task.kt_s - ts) / dt - 1e-9)));
  // Dense check: the planted-foot equalities at every knot, joint limits on q(t), q̇(t)
  // themselves rather than on the control points.
  limits_on_control_points_ = false;
  build(uniformKnots(task.kt_s, options.single_support_ratio, ns, nd, 1));
}

GaitProblem::GaitProblem(const model::Model& model, const spline::SplineTrajectory& traj,
                         const spline::CyclicSubspace& cyclic, const ProblemOptions& options, Task task,
                         Cost cost, const std::vector<double>& extra_s)
    : model_(model), traj_(traj), cyclic_(cyclic), options_(options), task_(task), cost_(cost),
      phases_(options.single_support_ratio, options.split == Split::kLeastSquares, options.load_share_points), extra_s_(extra_s) {
  checkTask(task);
  std::vector<Knot> knots = uniformKnots(task.kt_s, options.single_support_ratio, options.collocation_single,
                                         options.collocation_double, options.planted_every);
  const double ts = options.single_support_ratio * task.kt_s;
  double last_planted_u = 0.0;
  for (const Knot& k : knots)
    if (k.planted) last_planted_u = std::max(last_planted_u, k.u);
  for (const double s : extra_s) {
    if (!(s > 0.0 && s < 1.0))
      throw std::invalid_argument("collocation: added time " + std::to_string(s) + " is outside (0, 1)");
    Knot k;  // inequality rows only: no cost weight, no planted-foot equalities
    k.s = s;
    k.t = s * task.kt_s;
    k.weight = 0.0;
    if (k.t >= ts) {
      k.phase = model::Phase::kDoubleSupport;
      k.u = (k.t - ts) / (task.kt_s - ts);
      // A transition ends in the next gait's state, whose front foot may not quite be at rest
      // (a prediction's): after the last planted knot a band could not hold, so there the dense
      // check only reports the drift.
      k.band = cyclic.cyclic() || k.u < last_planted_u;
    }
    knots.push_back(k);
  }
  std::stable_sort(knots.begin(), knots.end(), [](const Knot& a, const Knot& b) { return a.t < b.t; });
  build(std::move(knots));
}

GaitProblem::~GaitProblem() = default;

void GaitProblem::makeBlocks() {
  const BlockContext ctx{model_, options_, task_};
  blocks_.clear();
  if (!limits_on_control_points_) {
    blocks_.push_back(std::make_unique<JointPositionBlock>(ctx));
    blocks_.push_back(std::make_unique<JointVelocityBlock>(ctx));
  }
  blocks_.push_back(std::make_unique<PostureBlock>(ctx));
  blocks_.push_back(std::make_unique<TorqueBlock>(ctx));
  blocks_.push_back(std::make_unique<ContactBlock>(ctx));
  blocks_.push_back(std::make_unique<ClearanceBlock>(ctx));
  blocks_.push_back(std::make_unique<LiftOffBlock>(ctx));
  blocks_.push_back(std::make_unique<PlantedBlock>(ctx));
  blocks_.push_back(std::make_unique<PlantedBandBlock>(ctx));
}

void GaitProblem::layoutSupport(const Knot& k, KnotLayout& L, const Eigen::SparseMatrix<double, Eigen::RowMajor>& P,
                                const KnotLayout* like) const {
  const int n = traj_.spline().size();
  const double kt = task_.kt_s;
  const bool shares = options_.split == Split::kLoadShare;
  const int n_share = phases_.shareBasis().size();
  L.time_scale = {1.0, 1.0 / kt, 1.0 / (kt * kt)};
  const bool ds_shares = shares && k.phase == model::Phase::kDoubleSupport;
  std::vector<int> share_positions;  // position in support of each free load-share control point
  if (like) {
    // The same spline interval and phase: the same support and chain map (only the basis
    // values differ).
    L.support_indices = like->support_indices;
    L.pmap = like->pmap;
    L.columns_by_mask = like->columns_by_mask;
    for (const auto& [pos, value] : like->lambda_map) share_positions.push_back(pos);
  } else {
    std::map<int, int> position;  // x index → position in support
    std::vector<std::vector<std::pair<int, double>>> raw(6 * L.basis.count);
    for (int j = 0; j < 6; ++j)
      for (int b = 0; b < L.basis.count; ++b) {
        const int pi = j * n + L.basis.first + b;
        for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(P, pi); it; ++it) {
          raw[j * L.basis.count + b].emplace_back(static_cast<int>(it.col()), it.value());
          position[static_cast<int>(it.col())] = 0;
        }
      }
    if (ds_shares)
      for (int m = 0; m < n_share - 2; ++m) position[nz_ + m] = 0;
    auto support = std::make_shared<std::vector<int>>();
    support->reserve(position.size());
    for (auto& [index, pos] : position) {
      pos = static_cast<int>(support->size());
      support->push_back(index);
    }
    L.support_indices = std::move(support);
    auto pmap = std::make_shared<std::vector<std::vector<std::pair<int, double>>>>(raw.size());
    for (std::size_t r = 0; r < raw.size(); ++r)
      for (const auto& [col, value] : raw[r]) (*pmap)[r].emplace_back(position[col], value);
    L.pmap = std::move(pmap);
    L.columns_by_mask = std::make_shared<std::map<unsigned, std::vector<int>>>();
    if (ds_shares)
      for (int m = 0; m < n_share - 2; ++m) share_positions.push_back(position[nz_ + m]);
  }
  if (ds_shares) {
    spline::BasisRow share;
    phases_.shareBasis().basis(k.u, 0, share);
    std::vector<double> value(n_share, 0.0);
    for (int b = 0; b < share.count; ++b) value[share.first + b] = share.value[0][b];
    for (int m = 0; m < n_share - 2; ++m) L.lambda_map.emplace_back(share_positions[m], value[m + 1]);
  }
  // The rows of B from the chain map alone: joint j's q, q̇, q̈ (rows j, 6 + j, 12 + j) touch
  // the same support positions, summed over the basis functions in the same order as a dense
  // B would be; each row's non-zeros in increasing position. (A dense B, 19 × the support, was
  // most of the dense grid's layout time.)
  const int S = static_cast<int>(L.support().size());
  // Scratch, reused across knots and problems (this runs for every knot of a dense grid).
  thread_local std::vector<double> sum;
  thread_local std::vector<char> seen;
  thread_local std::vector<int> touched;
  thread_local std::array<std::vector<std::pair<int, double>>, kLocalInputs> rows;
  sum.assign(3 * static_cast<std::size_t>(S), 0.0);
  seen.assign(static_cast<std::size_t>(S), 0);
  for (int j = 0; j < 6; ++j) {
    touched.clear();
    for (int b = 0; b < L.basis.count; ++b)
      for (const auto& [pos, value] : (*L.pmap)[j * L.basis.count + b]) {
        if (!seen[pos]) seen[pos] = 1, touched.push_back(pos);
        for (int o = 0; o < 3; ++o) sum[o * S + pos] += L.basis.value[o][b] * L.time_scale[o] * value;
      }
    std::sort(touched.begin(), touched.end());
    for (int o = 0; o < 3; ++o) {
      std::vector<std::pair<int, double>>& row = rows[6 * o + j];
      row.clear();
      for (const int pos : touched)
        if (sum[o * S + pos] != 0.0) row.emplace_back(pos, sum[o * S + pos]);
    }
    for (const int pos : touched) seen[pos] = 0;
  }
  std::vector<std::pair<int, double>>& share_row = rows[18];
  share_row.clear();
  for (const auto& [pos, value] : L.lambda_map)
    if (value != 0.0) share_row.emplace_back(pos, value);
  std::sort(share_row.begin(), share_row.end());
  std::size_t total = 0;
  for (const auto& row : rows) total += row.size();
  L.B_entries.clear();
  L.B_entries.reserve(total);
  for (int r = 0; r < kLocalInputs; ++r) {
    L.B_begin[r] = static_cast<int>(L.B_entries.size());
    L.B_entries.insert(L.B_entries.end(), rows[r].begin(), rows[r].end());
  }
  L.B_begin[kLocalInputs] = static_cast<int>(L.B_entries.size());
}

void GaitProblem::layoutRows(const Knot& k, KnotLayout& L) {
  L.row_begin = num_rows_;
  L.jac_begin = jac_nnz_;
  L.block_rows.clear();
  L.row_columns.clear();
  L.row_scale.clear();
  L.block_rows.reserve(blocks_.size());
  int total = 0;
  for (const auto& block : blocks_) total += block->rows(k);
  L.row_columns.reserve(static_cast<std::size_t>(total));
  L.row_scale.reserve(static_cast<std::size_t>(total));
  for (const auto& block : blocks_) {
    const int nr = block->rows(k);
    L.block_rows.push_back(nr);
    for (int r = 0; r < nr; ++r) {
      L.row_scale.push_back(block->scale(k, r));
      const unsigned mask = block->jointMask(k, r);
      auto [it, fresh] = L.columns_by_mask->try_emplace(mask);
      if (fresh) {  // the support columns that the joints of `mask` (and λ with all six) touch
        std::vector<char> used(L.support().size(), 0);
        for (int j = 0; j < 6; ++j) {
          if (!(mask & (1u << j))) continue;
          for (int b = 0; b < L.basis.count; ++b)
            for (const auto& [pos, value] : (*L.pmap)[j * L.basis.count + b]) used[pos] = 1;
        }
        if (mask == 0x3fu)
          for (const auto& [pos, value] : L.lambda_map) used[pos] = 1;
        for (std::size_t c = 0; c < used.size(); ++c)
          if (used[c]) it->second.push_back(static_cast<int>(c));
      }
      L.row_columns.push_back(&it->second);
      jac_nnz_ += static_cast<int>(it->second.size());
    }
  }
  L.rows = static_cast<int>(L.row_columns.size());
  num_rows_ += L.rows;
}

void GaitProblem::build(std::vector<Knot> knots) {
  knots_ = std::move(knots);
  if (!cyclic_.cyclic()) {
    // A transition: its state at t = 0 is the previous gait's and at t = k_t the next one's,
    // both fixed, and within the first and the last collocation interval it still depends
    // mostly on those fixed control points. The rows there are the two gaits' own violations,
    // not this step's to meet (a prediction's small ones would make the step infeasible), so
    // neither the collocation, nor the dense check, nor the added knots constrain them.
    const double head = options_.single_support_ratio / options_.collocation_single;
    const double tail = (1.0 - options_.single_support_ratio) / options_.collocation_double;
    for (Knot& k : knots_)
      if (k.s < head - 1e-12 || k.s > 1.0 - tail + 1e-12) k.constrained = k.planted = k.liftoff = k.band = false;
  }
  nz_ = cyclic_.dimension();
  nw_ = phases_.numW();
  makeBlocks();
  const Eigen::SparseMatrix<double, Eigen::RowMajor> P = cyclic_.P();  // rows of P, for the chain rule p → z
  layouts_.assign(knots_.size(), KnotLayout{});
  num_rows_ = 0;
  jac_nnz_ = 0;
  // Knots in the same spline interval and phase share their support (the dense grid has
  // about 25 knots per interval): the first one's layout is the pattern of the others.
  std::map<std::tuple<int, int, bool>, std::size_t> first_of;
  const bool shares = options_.split == Split::kLoadShare;
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    spline::BasisRow& basis = layouts_[i].basis;  // orders 0..2, which layoutSupport() reads
    traj_.spline().basis(knots_[i].s, 2, basis);
    const auto key = std::make_tuple(basis.first, basis.count, shares && knots_[i].phase == model::Phase::kDoubleSupport);
    const auto [it, fresh] = first_of.try_emplace(key, i);
    layoutSupport(knots_[i], layouts_[i], P, fresh ? nullptr : &layouts_[it->second]);
    layoutRows(knots_[i], layouts_[i]);
  }
  buildLinearRows();
  linear_row_begin_ = num_rows_;
  num_rows_ += static_cast<int>(linear_.size());
  linear_jac_begin_ = jac_nnz_;
  for (const LinearRow& row : linear_) jac_nnz_ += static_cast<int>(row.entries.size());
}

void GaitProblem::buildLinearRows() {
  linear_.clear();
  // Load share non-decreasing: w_m − w_{m−1} ≥ 0 (the ends are the bounds 0 ≤ w ≤ 1).
  for (int m = 1; m < nw_; ++m)
    linear_.push_back({"load_share", 0.0, kInf, {{nz_ + m - 1, -1.0}, {nz_ + m, 1.0}}});
  if (!limits_on_control_points_) return;
  // Joint limits on the control points: by the convex-hull property of B-splines they then
  // hold at every t, not only at the collocation times. Positions of the free control points
  // are variable bounds; the eliminated ones (cyclic end conditions) are rows here.
  // Velocities: q̇_j is a spline of degree d − 1 with control points
  // d (c_{i+1} − c_i) / (t_{i+d+1} − t_{i+1}) / k_t.
  const Eigen::SparseMatrix<double, Eigen::RowMajor> P = cyclic_.P();
  const int n = traj_.spline().size(), d = traj_.spline().degree();
  const std::vector<double>& knots = traj_.spline().knots();
  const double shrink = 1.0 - options_.limit_margin;
  const auto prow = [&](int pi) {
    std::map<int, double> e;
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(P, pi); it; ++it)
      e[static_cast<int>(it.col())] += it.value();
    return e;
  };
  // A transition's fixed control points (p0) are constants: they shift a row's bounds, and a
  // row of fixed points alone is left out (nothing can change it).
  const std::vector<int>& free = cyclic_.freeIndices();
  const Eigen::VectorXd& p0 = cyclic_.p0();
  std::vector<char> is_free(traj_.numParams(), 0);
  for (const int f : free) is_free[f] = 1;
  const auto add = [&](LinearRow row, double constant) {
    if (row.entries.empty()) return;
    row.lower -= constant;
    row.upper -= constant;
    linear_.push_back(std::move(row));
  };
  for (int j = 0; j < 6; ++j) {
    const model::JointLimits& l = model_.limits[j];
    const double half = 0.5 * (l.upper - l.lower) * shrink, mid = 0.5 * (l.upper + l.lower);
    for (int i = 0; i < n; ++i) {
      if (is_free[j * n + i]) continue;
      LinearRow row{"joint_position", mid - half, mid + half, {}};
      for (const auto& [col, v] : prow(j * n + i)) row.entries.emplace_back(col, v);
      add(row, p0[j * n + i]);
    }
    const double vmax = l.velocity * shrink;
    for (int i = 0; i + 1 < n; ++i) {
      const double f = d / (knots[i + d + 1] - knots[i + 1]) / task_.kt_s;
      std::map<int, double> e;
      for (const auto& [col, v] : prow(j * n + i + 1)) e[col] += f * v;
      for (const auto& [col, v] : prow(j * n + i)) e[col] -= f * v;
      LinearRow row{"joint_velocity", -vmax, vmax, {}};
      for (const auto& [col, v] : e)
        if (v != 0.0) row.entries.emplace_back(col, v);
      add(row, f * (p0[j * n + i + 1] - p0[j * n + i]));
    }
  }
}

GaitProblem::RowInfo GaitProblem::rowInfo(int row) const {
  for (std::size_t i = 0; i < layouts_.size(); ++i) {
    const KnotLayout& L = layouts_[i];
    if (row < L.row_begin || row >= L.row_begin + L.rows) continue;
    int r = row - L.row_begin;
    for (std::size_t b = 0; b < blocks_.size(); ++b) {
      if (r < L.block_rows[b]) return {blocks_[b]->name(), static_cast<int>(i), r};
      r -= L.block_rows[b];
    }
  }
  if (row >= linear_row_begin_ && row < num_rows_)
    return {linear_[row - linear_row_begin_].block, -1, row - linear_row_begin_};
  throw std::out_of_range("constraint row " + std::to_string(row) + " does not exist");
}

std::vector<int> GaitProblem::rowsIn(const GaitProblem& other) const {
  std::vector<int> map(num_rows_, -1);
  std::size_t j = 0;  // both knot lists are sorted by time; one time may hold two knots (touchdown)
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    const Knot& k = knots_[i];
    while (j < other.knots_.size() && other.knots_[j].t < k.t - 1e-12) ++j;
    for (std::size_t c = j; c < other.knots_.size() && other.knots_[c].t <= k.t + 1e-12; ++c) {
      const Knot& o = other.knots_[c];
      const KnotLayout &L = layouts_[i], &M = other.layouts_[c];
      if (o.phase != k.phase || o.planted != k.planted || o.band != k.band || L.block_rows != M.block_rows) continue;
      for (int r = 0; r < L.rows; ++r) map[L.row_begin + r] = M.row_begin + r;
      break;
    }
  }
  if (linear_.size() == other.linear_.size())
    for (std::size_t r = 0; r < linear_.size(); ++r)
      map[linear_row_begin_ + r] = other.linear_row_begin_ + static_cast<int>(r);
  return map;
}

std::vector<std::string> GaitProblem::blockNames() const {
  std::vector<std::string> names;
  for (const auto& b : blocks_) names.push_back(b->name());
  return names;
}

void GaitProblem::variableBounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const {
  lower.setConstant(numVariables(), -kInf);
  upper.setConstant(numVariables(), kInf);
  lower.tail(nw_).setZero();
  upper.tail(nw_).setOnes();
  if (!limits_on_control_points_) return;
  const int n = traj_.spline().size();
  const double shrink = 1.0 - options_.limit_margin;
  const std::vector<int>& free = cyclic_.freeIndices();
  for (int i = 0; i < nz_; ++i) {
    const model::JointLimits& l = model_.limits[free[i] / n];
    const double half = 0.5 * (l.upper - l.lower) * shrink, mid = 0.5 * (l.upper + l.lower);
    lower[i] = mid - half;
    upper[i] = mid + half;
  }
}

void GaitProblem::unscaledBounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const {
  lower.resize(num_rows_);
  upper.resize(num_rows_);
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    const KnotLayout& L = layouts_[i];
    int row = L.row_begin;
    for (std::size_t b = 0; b < blocks_.size(); ++b) {
      if (L.block_rows[b] == 0) continue;
      blocks_[b]->bounds(knots_[i], lower.data() + row, upper.data() + row);
      row += L.block_rows[b];
    }
  }
  for (std::size_t r = 0; r < linear_.size(); ++r) {
    lower[linear_row_begin_ + r] = linear_[r].lower;
    upper[linear_row_begin_ + r] = linear_[r].upper;
  }
}

void GaitProblem::constraintBounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const {
  unscaledBounds(lower, upper);
  for (const KnotLayout& L : layouts_)
    for (int r = 0; r < L.rows; ++r) {
      lower[L.row_begin + r] *= L.row_scale[r];
      upper[L.row_begin + r] *= L.row_scale[r];
    }
}

double GaitProblem::objectiveScale() const {
  if (cost_ == Cost::kVelocity) return 1.0;
  double sum = 0.0;
  for (const model::JointLimits& l : model_.limits) sum += l.effort * l.effort;
  return 6.0 / sum;
}

void GaitProblem::jacobianPattern(std::vector<int>& rows, std::vector<int>& cols) const {
  rows.clear();
  cols.clear();
  rows.reserve(jac_nnz_);
  cols.reserve(jac_nnz_);
  for (const KnotLayout& L : layouts_)
    for (int r = 0; r < L.rows; ++r)
      for (const int c : *L.row_columns[r]) {
        rows.push_back(L.row_begin + r);
        cols.push_back(L.support()[c]);
      }
  for (std::size_t r = 0; r < linear_.size(); ++r)
    for (const auto& [col, v] : linear_[r].entries) {
      rows.push_back(linear_row_begin_ + static_cast<int>(r));
      cols.push_back(col);
    }
}

Eigen::VectorXd GaitProblem::splineParameters(const Eigen::VectorXd& x) const {
  return cyclic_.toP(x.head(nz_));
}

double GaitProblem::loadShare(const Eigen::VectorXd& w, double u) const { return phases_.loadShare(w, u); }

model::ContactT<double> GaitProblem::contactAt(const Eigen::VectorXd& x, double s) const {
  return phases_.contactAt(x.tail(nw_), s);
}

Eigen::VectorXd GaitProblem::defaultDistribution() const {
  // Control points at the Greville abscissae give the linear ramp λ = ρ = u.
  const int n_share = phases_.shareBasis().size();
  Eigen::VectorXd w(nw_);
  if (nw_ == 0) return w;
  const std::vector<double>& knots = phases_.shareBasis().knots();
  const int degree = phases_.shareBasis().degree();
  for (int m = 1; m < n_share - 1; ++m) {
    double greville = 0.0;
    for (int i = 1; i <= degree; ++i) greville += knots[m + i];
    w[m - 1] = greville / degree;
  }
  return w;
}

GaitProblem::Local GaitProblem::localInputs(const KnotLayout& L, const Eigen::VectorXd& p,
                                            const Eigen::VectorXd& x, const Knot& k) const {
  const int n = traj_.spline().size();
  Local u = Local::Zero();
  for (int j = 0; j < 6; ++j)
    for (int b = 0; b < L.basis.count; ++b) {
      const double c = p[j * n + L.basis.first + b];
      for (int o = 0; o < 3; ++o) u[6 * o + j] += L.basis.value[o][b] * c * L.time_scale[o];
    }
  if (options_.split == Split::kLoadShare && k.phase == model::Phase::kDoubleSupport)
    u[18] = loadShare(x.tail(nw_), k.u);
  return u;
}

template <typename S>
void GaitProblem::setInputs(const Local& u, KnotEval<S>& e) const {
  for (int j = 0; j < 6; ++j) {
    if constexpr (std::is_same_v<S, double>) {
      e.q[j] = u[j];
      e.v[j] = u[6 + j];
      e.a[j] = u[12 + j];
    } else {
      using D = typename S::DerType;  // set in place: an AD value assigned would be copied
      e.q[j].value() = u[j];
      e.q[j].derivatives() = D::Unit(j);
      e.v[j].value() = u[6 + j];
      e.v[j].derivatives() = D::Unit(6 + j);
      e.a[j].value() = u[12 + j];
      e.a[j].derivatives() = D::Unit(12 + j);
    }
  }
  if constexpr (std::is_same_v<S, double>) {
    e.lambda = u[18];
  } else {
    e.lambda.value() = u[18];
    e.lambda.derivatives() = S::DerType::Unit(18);
  }
  model::ContactT<S> contact = model::ContactT<S>::single();
  if (e.knot->phase == model::Phase::kDoubleSupport)
    contact = options_.split == Split::kLeastSquares
                  ? model::ContactT<S>::leastSquares()
                  : model::ContactT<S>::loadShare(e.lambda, e.lambda);
  model::inverseDynamics(model_, e.data, e.q, e.v, e.a, contact);
}

template <typename S>
void GaitProblem::fillKnot(const KnotLayout& L, const Eigen::VectorXd& p,
                           const Eigen::VectorXd& x, KnotEval<S>& e) const {
  setInputs(localInputs(L, p, x, *e.knot), e);
}

template <typename S>
void GaitProblem::knotRows(const KnotLayout& L, const KnotEval<S>& e, S* rows) const {
  int row = 0;
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    if (L.block_rows[b] == 0) continue;
    blocks_[b]->eval(e, rows + row);
    row += L.block_rows[b];
  }
}

namespace {

/// Chain rule: derivatives over the local inputs → entries over the knot's support.
template <typename Layout>
void chain(const Layout& L, const Eigen::Matrix<double, kLocalInputs, 1>& d, double* out) {
  std::fill(out, out + L.support().size(), 0.0);
  const int count = L.basis.count;
  for (int j = 0; j < 6; ++j) {
    const double dq = d[j] * L.time_scale[0], dv = d[6 + j] * L.time_scale[1],
                 da = d[12 + j] * L.time_scale[2];
    if (dq == 0.0 && dv == 0.0 && da == 0.0) continue;
    for (int b = 0; b < count; ++b) {
      const double c = dq * L.basis.value[0][b] + dv * L.basis.value[1][b] + da * L.basis.value[2][b];
      for (const auto& [pos, value] : (*L.pmap)[j * count + b]) out[pos] += c * value;
    }
  }
  for (const auto& [pos, value] : L.lambda_map) out[pos] += d[18] * value;
}

}  // namespace

void GaitProblem::evaluate(const Eigen::VectorXd& x, bool derivatives, Evaluation& out) const {
  if (x.size() != numVariables())
    throw std::invalid_argument("x has " + std::to_string(x.size()) + " entries; expected " +
                                std::to_string(numVariables()));
  Eigen::VectorXd& p = out.scratch.p;
  cyclic_.toP(x.head(nz_), p);
  out.cost = 0.0;
  out.g.resize(num_rows_);
  if (derivatives) {
    out.gradient.setZero(numVariables());
    out.jacobian.resize(jac_nnz_);
  }
  std::vector<double>& buffer = out.scratch.chain;
  if (!derivatives) {
    KnotEval<double> e(model_);
    for (std::size_t i = 0; i < knots_.size(); ++i) {
      const KnotLayout& L = layouts_[i];
      e.knot = &knots_[i];
      fillKnot(L, p, x, e);
      out.cost += knots_[i].weight * costIntegrand(cost_, e);
      knotRows(L, e, out.g.data() + L.row_begin);
      for (int r = 0; r < L.rows; ++r) out.g[L.row_begin + r] *= L.row_scale[r];
    }
    linearRows(x, out, false);
    return;
  }
  KnotEval<AD19> e(model_);
  std::vector<AD19>& rows = out.scratch.rows;
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    const KnotLayout& L = layouts_[i];
    e.knot = &knots_[i];
    fillKnot(L, p, x, e);
    buffer.resize(L.support().size());
    const AD19 integrand = costIntegrand(cost_, e);
    out.cost += knots_[i].weight * integrand.value();
    chain(L, integrand.derivatives(), buffer.data());
    const std::vector<int>& support = L.support();
    for (std::size_t c = 0; c < support.size(); ++c) out.gradient[support[c]] += knots_[i].weight * buffer[c];
    rows.resize(L.rows);
    knotRows(L, e, rows.data());
    double* jac = out.jacobian.data() + L.jac_begin;
    for (int r = 0; r < L.rows; ++r) {
      const double scale = L.row_scale[r];
      out.g[L.row_begin + r] = scale * rows[r].value();
      chain(L, rows[r].derivatives(), buffer.data());
      for (const int c : *L.row_columns[r]) *jac++ = scale * buffer[c];
    }
  }
  linearRows(x, out, true);
}

void GaitProblem::buildHessianPattern() const {
  if (!hess_index_.empty()) return;
  // The lower triangle's entries numbered as they first appear (a table: n is a few hundred).
  const std::size_t n = static_cast<std::size_t>(numVariables());
  std::vector<int> index(n * (n + 1) / 2, -1);
  hess_index_.resize(knots_.size());
  // Knots that share a support (one spline interval and phase) share their entries' slots.
  std::map<const std::vector<int>*, std::shared_ptr<const std::vector<int>>> by_support;
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    const std::vector<int>& S = layouts_[i].support();
    std::shared_ptr<const std::vector<int>>& slots = by_support[&S];
    if (!slots) {
      auto fresh = std::make_shared<std::vector<int>>();
      fresh->reserve(S.size() * (S.size() + 1) / 2);
      for (std::size_t a = 0; a < S.size(); ++a)
        for (std::size_t b = 0; b <= a; ++b) {
          const int r = std::max(S[a], S[b]), c = std::min(S[a], S[b]);
          int& slot = index[static_cast<std::size_t>(r) * (static_cast<std::size_t>(r) + 1) / 2 + static_cast<std::size_t>(c)];
          if (slot < 0) {
            slot = static_cast<int>(hess_rows_.size());
            hess_rows_.push_back(r);
            hess_cols_.push_back(c);
          }
          fresh->push_back(slot);
        }
      slots = std::move(fresh);
    }
    hess_index_[i] = slots;
  }
}

void GaitProblem::hessianPattern(std::vector<int>& rows, std::vector<int>& cols) const {
  buildHessianPattern();
  rows = hess_rows_;
  cols = hess_cols_;
}

int GaitProblem::hessianNonZeros() const {
  buildHessianPattern();
  return static_cast<int>(hess_rows_.size());
}

void GaitProblem::hessian(const Eigen::VectorXd& x, double sigma, const double* multipliers,
                          Eigen::VectorXd& values, double h) const {
  HessianParts parts;
  hessianParts(x, parts, h);
  hessian(parts, sigma, multipliers, values);
}

namespace {

/// Whether knot rows [begin, begin + rows) carry a multiplier.
bool weighted(const double* multipliers, int begin, int rows) {
  for (int r = 0; r < rows; ++r)
    if (multipliers[begin + r] != 0.0) return true;
  return false;
}

}  // namespace

void GaitProblem::neededHessianParts(const Eigen::VectorXd& x, HessianParts& parts, const double* multipliers,
                                     double h) const {
  parts.x = x;
  parts.h = h;
  parts.knots.assign(knots_.size(), HessianParts::Knot{});
  completeHessianParts(parts, multipliers);
}

void GaitProblem::completeHessianParts(HessianParts& parts, const double* multipliers) const {
  if (parts.knots.size() != knots_.size())
    throw std::invalid_argument("Hessian parts of " + std::to_string(parts.knots.size()) + " knots; expected " +
                                std::to_string(knots_.size()));
  std::optional<Eigen::VectorXd> p;
  std::optional<KnotEval<AD19>> e;
  std::vector<AD19> rows;
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    HessianParts::Knot& part = parts.knots[i];
    if (part.differences.size() > 0) continue;
    const KnotLayout& L = layouts_[i];
    const bool cost = cost_ == Cost::kTorque && knots_[i].weight != 0.0;
    if (!cost && !weighted(multipliers, L.row_begin, L.rows)) continue;
    if (!p) p = splineParameters(parts.x);
    if (!e) e.emplace(model_);
    knotHessianPart(i, *p, parts.x, *e, rows, part, parts.h);
  }
}

void GaitProblem::hessianParts(const Eigen::VectorXd& x, HessianParts& parts, double h) const {
  parts.x = x;
  parts.h = h;
  parts.knots.resize(knots_.size());
  const Eigen::VectorXd p = splineParameters(x);
  KnotEval<AD19> e(model_);
  std::vector<AD19> rows;
  for (std::size_t i = 0; i < knots_.size(); ++i) knotHessianPart(i, p, x, e, rows, parts.knots[i], h);
}

void GaitProblem::hessianParts(const Eigen::VectorXd& x, HessianParts& parts, const GaitProblem& from,
                               const HessianParts& from_parts, double h) const {
  if (from_parts.knots.size() != from.knots_.size())
    throw std::invalid_argument("Hessian parts of " + std::to_string(from_parts.knots.size()) + " knots; expected " +
                                std::to_string(from.knots_.size()));
  parts.x = x;
  parts.h = h;
  parts.knots.resize(knots_.size());
  const Eigen::VectorXd p = splineParameters(x);
  KnotEval<AD19> e(model_);
  std::vector<AD19> rows;
  std::size_t j = 0;  // both knot lists are sorted by time
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    const Knot& k = knots_[i];
    while (j < from.knots_.size() && from.knots_[j].s < k.s - 1e-12) ++j;
    bool same = false;
    for (std::size_t c = j; c < from.knots_.size() && from.knots_[c].s <= k.s + 1e-12; ++c) {
      const Knot& o = from.knots_[c];
      if (o.phase == k.phase && o.constrained == k.constrained && o.liftoff == k.liftoff && o.planted == k.planted &&
          o.band == k.band && o.weight == k.weight && from.layouts_[c].rows == layouts_[i].rows) {
        parts.knots[i] = from_parts.knots[c];
        same = true;
        break;
      }
    }
    if (!same) knotHessianPart(i, p, x, e, rows, parts.knots[i], h);
  }
}

void GaitProblem::knotHessianPart(std::size_t i, const Eigen::VectorXd& p, const Eigen::VectorXd& x,
                                  KnotEval<AD19>& e, std::vector<AD19>& rows, HessianParts::Knot& part,
                                  double h) const {
  const KnotLayout& L = layouts_[i];
  const Knot& k = knots_[i];
  e.knot = &k;
  rows.resize(L.rows);
  // Every row is affine in q̈ (inverse dynamics is linear in it, the foot acceleration
  // too), so differences are taken along q, q̇ and λ only; the q̈ columns follow by
  // symmetry, and the q̈–q̈ block is the cost's own: 0 for |q̇|², 2 Jᵀ J for |τ|² with
  // J = ∂τ/∂q̈, exact from the AD derivatives.
  part.directions.clear();
  for (int d = 0; d < 12; ++d) part.directions.push_back(d);
  if (!L.lambda_map.empty()) part.directions.push_back(18);
  const int nd = static_cast<int>(part.directions.size());
  // Column block d, row 0 the cost's gradient, then each row's: at u0 first, then the
  // differences overwrite them.
  auto& D = part.differences;
  D.resize(1 + L.rows, kLocalInputs * nd);
  Eigen::Matrix<double, Eigen::Dynamic, kLocalInputs, Eigen::RowMajor> g0(1 + L.rows, kLocalInputs);
  const auto gradients = [&](const Local& u, auto&& out) {
    setInputs(u, e);
    out.row(0) = costIntegrand(cost_, e).derivatives().transpose();
    knotRows(L, e, rows.data());
    for (int r = 0; r < L.rows; ++r) out.row(1 + r) = rows[r].derivatives().transpose();
  };
  const Local u0 = localInputs(L, p, x, k);
  gradients(u0, g0);
  // ∂τ/∂q̈ at u0, read before the differences below overwrite the knot's state.
  for (int j = 0; j < 6; ++j) part.dtau_da.row(j) = e.data.tau[j].derivatives().segment<6>(12).transpose();
  for (int c = 0; c < nd; ++c) {
    const int d = part.directions[c];
    Local u = u0;
    const double step = h * std::max(1.0, std::abs(u0[d]));
    u[d] += step;
    auto block = D.middleCols<kLocalInputs>(kLocalInputs * c);
    gradients(u, block);
    block = (block - g0) / step;
  }
}

void GaitProblem::hessian(const HessianParts& parts, double sigma, const double* multipliers,
                          Eigen::VectorXd& values) const {
  buildHessianPattern();
  if (parts.knots.size() != knots_.size())
    throw std::invalid_argument("Hessian parts of " + std::to_string(parts.knots.size()) + " knots; expected " +
                                std::to_string(knots_.size()));
  values.setZero(static_cast<int>(hess_rows_.size()));
  using Matrix = Eigen::Matrix<double, kLocalInputs, kLocalInputs>;
  Eigen::MatrixXd T, Hx;
  Eigen::VectorXd weights, columns;
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    const KnotLayout& L = layouts_[i];
    const Knot& k = knots_[i];
    const HessianParts::Knot& part = parts.knots[i];
    if (part.differences.size() == 0) {
      // Without differences (neededHessianParts()): the velocity cost's exact Hessian alone
      // (its integrand is |q̇|², and q̇ is local inputs 6..11).
      if (weighted(multipliers, L.row_begin, L.rows) || (cost_ == Cost::kTorque && k.weight != 0.0))
        throw std::invalid_argument("Hessian parts of knot " + std::to_string(i) +
                                    " are missing, and its rows carry multipliers or its cost needs them");
      if (k.weight == 0.0 || sigma == 0.0) continue;
      Matrix Hs = Matrix::Zero();
      Hs.diagonal().segment<6>(6).setConstant(2.0 * sigma * k.weight);
      addKnotHessian(i, Hs, T, Hx, values);
      continue;
    }
    if (part.differences.rows() != 1 + L.rows ||
        part.differences.cols() != kLocalInputs * static_cast<Eigen::Index>(part.directions.size()))
      throw std::invalid_argument("Hessian parts of knot " + std::to_string(i) + " do not fit its " +
                                  std::to_string(L.rows) + " rows");
    // The columns along the differenced inputs: the differences weighted by σ w (the cost)
    // and by each row's scaled multiplier.
    weights.resize(1 + L.rows);
    weights[0] = sigma * k.weight;
    int active_rows = 0;
    for (int r = 0; r < L.rows; ++r) {
      weights[1 + r] = multipliers[L.row_begin + r] * L.row_scale[r];
      active_rows += weights[1 + r] != 0.0;
    }
    // Nothing weights this knot (σ = 0 and no multiplier on its rows): it adds nothing.
    if (weights[0] == 0.0 && active_rows == 0) continue;
    // Near a solution most rows are inactive (no multiplier): only the others' differences.
    if (2 * active_rows < L.rows) {
      columns.noalias() = weights[0] * part.differences.row(0).transpose();
      for (int r = 0; r < L.rows; ++r)
        if (weights[1 + r] != 0.0) columns.noalias() += weights[1 + r] * part.differences.row(1 + r).transpose();
    } else {
      columns.noalias() = part.differences.transpose() * weights;
    }
    Matrix H = Matrix::Zero();
    for (std::size_t c = 0; c < part.directions.size(); ++c)
      H.col(part.directions[c]) = columns.segment<kLocalInputs>(kLocalInputs * static_cast<Eigen::Index>(c));
    for (int d = 12; d < 18; ++d) H.col(d) = H.row(d).transpose();
    H.block<6, 6>(12, 12).setZero();
    if (cost_ == Cost::kTorque)
      H.block<6, 6>(12, 12) = 2.0 * sigma * k.weight * part.dtau_da.transpose() * part.dtau_da;
    const Matrix Hs = 0.5 * (H + H.transpose());
    addKnotHessian(i, Hs, T, Hx, values);
  }
}

void GaitProblem::addKnotHessian(std::size_t i, const Eigen::Matrix<double, kLocalInputs, kLocalInputs>& Hs,
                                 Eigen::MatrixXd& T, Eigen::MatrixXd& Hx, Eigen::VectorXd& values) const {
  const KnotLayout& L = layouts_[i];
  // Hx = Bᵀ Hs B with B's sparsity: T = Hs B, then Hx = Bᵀ T.
  const int ns = static_cast<int>(L.support().size());
  T.setZero(kLocalInputs, ns);
  for (int l = 0; l < kLocalInputs; ++l)
    for (const auto& [b, coef] : L.bRow(l)) T.col(b) += coef * Hs.col(l);
  // Hx is symmetric: built and read by columns (contiguous), column a = Σ_r B(r, a) T(r, :)ᵀ
  // from T's rows laid out contiguously.
  thread_local Eigen::Matrix<double, kLocalInputs, Eigen::Dynamic, Eigen::RowMajor> rows;
  rows = T;
  Hx.setZero(ns, ns);
  for (int r = 0; r < kLocalInputs; ++r)
    for (const auto& [a, coef] : L.bRow(r)) Hx.col(a) += coef * rows.row(r).transpose();
  const std::vector<int>& S = L.support();
  const int* slot = hess_index_[i]->data();
  for (std::size_t a = 0; a < S.size(); ++a) {
    const double* column = Hx.col(static_cast<Eigen::Index>(a)).data();
    for (std::size_t b = 0; b <= a; ++b) values[*slot++] += column[b];
  }
}

void GaitProblem::linearRows(const Eigen::VectorXd& x, Evaluation& out, bool derivatives) const {
  int k = linear_jac_begin_;
  for (std::size_t r = 0; r < linear_.size(); ++r) {
    double g = 0.0;
    for (const auto& [col, v] : linear_[r].entries) {
      g += v * x[col];
      if (derivatives) out.jacobian[k++] = v;
    }
    out.g[linear_row_begin_ + r] = g;
  }
}

template <typename Visit>
void GaitProblem::forEachKnotViolation(const Eigen::VectorXd& x, Visit visit) const {
  const Eigen::VectorXd p = splineParameters(x);
  Eigen::VectorXd lo, up;
  unscaledBounds(lo, up);
  KnotEval<double> e(model_);
  std::vector<double> g;
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    const KnotLayout& L = layouts_[i];
    e.knot = &knots_[i];
    fillKnot(L, p, x, e);
    int row = L.row_begin;
    for (std::size_t b = 0; b < blocks_.size(); ++b) {
      const int nr = L.block_rows[b];
      if (nr == 0) continue;
      g.resize(nr);
      blocks_[b]->eval(e, g.data());
      for (int r = 0; r < nr; ++r)
        visit(static_cast<int>(i), blocks_[b]->violation(e, r, g[r], lo[row + r], up[row + r]), b, r);
      row += nr;
    }
  }
}

std::vector<double> GaitProblem::knotViolations(const Eigen::VectorXd& x) const {
  std::vector<double> v;
  violation(x, &v);
  return v;
}

Violation GaitProblem::violation(const Eigen::VectorXd& x, std::vector<double>* per_knot) const {
  Violation v;
  if (per_knot) per_knot->assign(knots_.size(), 0.0);
  // Keeps the largest violation and where it is (NaN counts as infinite).
  const auto consider = [&v](double viol, const std::string& block, double t, int row) {
    if (viol <= v.max) return;
    v.max = std::isnan(viol) ? kInf : viol;
    v.worst_block = block;
    v.worst_t = t;
    v.worst_row = row;
  };
  forEachKnotViolation(x, [&](int knot, double viol, std::size_t block, int row) {
    consider(viol, blocks_[block]->name(), knots_[knot].t, row);
    if (per_knot) (*per_knot)[knot] = std::isnan(viol) ? kInf : std::max((*per_knot)[knot], viol);
  });
  Evaluation lin;
  lin.g.resize(num_rows_);
  linearRows(x, lin, false);
  for (std::size_t r = 0; r < linear_.size(); ++r) {
    const LinearRow& row = linear_[r];
    const double g = lin.g[linear_row_begin_ + r];
    const double exceed = std::max({0.0, row.lower - g, g - row.upper});
    const bool two_sided = std::isfinite(row.lower) && std::isfinite(row.upper);
    consider(two_sided ? exceed / (row.upper - row.lower) : exceed, row.block, -1.0,
             static_cast<int>(r));  // not tied to a time
  }
  // Variable bounds (the free control points' positions, the load share in [0, 1]).
  Eigen::VectorXd xl, xu;
  variableBounds(xl, xu);
  for (int i = 0; i < numVariables(); ++i) {
    const double exceed = std::max({0.0, xl[i] - x[i], x[i] - xu[i]});
    consider(exceed / (xu[i] - xl[i]), i < nz_ ? "joint_position" : "load_share", -1.0, i);
  }
  return v;
}

void GaitProblem::writeTrajectory(const std::string& path, const Eigen::VectorXd& x, double dt) const {
  std::ofstream csv(path);
  if (!csv) throw std::invalid_argument("--trajectory: cannot write '" + path + "'");
  const ContactSchedule schedule = [&](double s) { return contactAt(x, s); };
  writeTrajectoryCsv(csv, model_,
                     sampleTrajectory(model_, traj_, splineParameters(x), task_, options_.single_support_ratio, dt,
                                      schedule));
  if (!csv) throw std::invalid_argument("--trajectory: cannot write '" + path + "'");
}

}  // namespace gaitsweep::gait
