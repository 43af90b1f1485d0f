#pragma once
/// \file
/// Adaptive sampling ([sweep.adaptive]). After the initial grid, each round fits the configured
/// learner (default settings) on the best result of every point done so far, scores its
/// predictions at seeded candidate points on the dense time grid, and adds the candidates where
/// the model is least trustworthy: the largest predicted dense violation (`violation`), GPR
/// variance (`variance`) or interpolated cross-validation error (`cv_error`), kept apart by
/// min_spacing. The rounds end at `rounds`, at `budget_points`, once the candidates' max
/// dense violation meets `target_violation`, or when no candidate is left; the row of each round
/// (table adaptive_round) says which. New points are ordinary tasks (leased, stored, resumable).
///
/// A round's decision depends only on the database and the config (seeded candidates, seeded
/// fits, scores independent of the thread count), and a round is stored in one transaction
/// with its points: a coordinator killed at any moment resumes without planning a point twice.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/learn/learner.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::adaptive {

/// The task box of the grid, [ks_min, ks_max] × [kt_min, kt_max].
struct Box {
  double ks_min = 0.0, ks_max = 1.0, kt_min = 0.0, kt_max = 1.0;
  Eigen::Vector2d unit(const Eigen::Vector2d& k) const;  //!< scaled to the unit square
};
Box gridBox(const config::GridOptions& grid);

/// `n` candidate points of round `round`: three quarters a Halton sequence (bases 2, 3) inside
/// the box, one quarter on its edges (a van der Corput sequence along the perimeter), both
/// shifted by seeded random offsets (Cranley–Patterson). Same seed and round, same points.
std::vector<Eigen::Vector2d> candidates(const Box& box, int n, std::uint64_t seed, int round);

/// The normalized spacing a round keeps when the sweep will hold `points_after` points:
/// `min_spacing`, or (0) 0.5 / √points_after (half the spacing of a uniform design of that
/// many points), at most half the grid's finer spacing.
double spacing(const config::Config& config, int points_after);

struct RoundOptions {
  int threads = 0;                  //!< for the fits and the scores (0: all cores); results do not depend on it
  std::function<void()> pump;       //!< called now and then during a round (the coordinator's heartbeats)
  std::function<void(const std::string&)> log;
};

/// What a round decided (also stored as its adaptive_round row).
struct RoundOutcome {
  store::AdaptiveRoundRow row;
  std::vector<Eigen::Vector2d> points;  //!< added (empty: the rounds have ended; row.stop_reason says why)
  bool recomputed = true;               //!< false: an ended round's row still held and was kept
};

/// Plans the next round of the sweep in `db` with `config`'s [sweep.adaptive] (the problem is
/// the database's own: sweepDefinition). Stores the round's row and points (Store::planRound).
/// Throws std::invalid_argument for a database without a sweep.
RoundOutcome planNextRound(store::Store& db, const config::Config& config, const RoundOptions& options = {});

/// The scores by which a round ranks candidates (larger: less trustworthy), from the training
/// data (K, X) and the predictions' dense violations `violation` at the candidates `cands`.
/// `fitted`: the round's model on (K, X), reused when it is the GPR that `variance` needs;
/// `neighbors`: kNN's n where `learner` is knn ([sweep.adaptive] neighbors).
/// Exposed for tests.
std::vector<double> criterionScores(const std::string& criterion, const std::string& learner, const Eigen::MatrixXd& K,
                                    const Eigen::MatrixXd& X, const std::vector<Eigen::Vector2d>& cands, const std::vector<double>& violation,
                                    const Box& box, int threads, const learn::Learner* fitted = nullptr, int neighbors = 5);

/// Greedy batch: the highest-scoring candidates, each at least `spacing` (unit-square distance)
/// from every `existing` point and from those picked before it; at most `n`. Ties go to the
/// lower index. Returns candidate indexes in pick order.
std::vector<int> pickSpaced(const std::vector<double>& score, const std::vector<Eigen::Vector2d>& cands,
                            const std::vector<Eigen::Vector2d>& existing, const Box& box, double spacing, int n);

// ---- assessment ------------------------------------------------------------------------

/// `n` seeded held-out points, uniform in the box (std::mt19937_64(seed)); another sequence
/// than the rounds' candidates, so an assessment never tests where a round chose to train.
std::vector<Eigen::Vector2d> heldOutPoints(const Box& box, int n, std::uint64_t seed);

struct PointScore {
  Eigen::Vector2d k;
  double max_violation_dense = 0.0;
  std::string worst_constraint;
};
struct Assessment {
  std::vector<PointScore> points;
  double max = 0.0, median = 0.0, p90 = 0.0;
  double feasible_share = 0.0;  //!< of points whose dense violation meets the problem's dense_tol
};

/// The dense violation of `predict`'s gaits ([z; w]) at `points`, each scored with the problem
/// of `def` at its own task (on `threads` threads; the result does not depend on it).
Assessment assess(const config::Definition& def, const std::function<Eigen::VectorXd(const Eigen::Vector2d&)>& predict,
                  const std::vector<Eigen::Vector2d>& points, int threads = 0,
                  const std::function<void()>& pump = {});

}  // namespace gaitsweep::adaptive
