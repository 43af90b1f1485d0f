#pragma once
/// \file
/// The stages after the sweep, each reading its input from the database and writing its
/// output there: curate (the best result per point, local-minima branches separated with
/// Gaussian mixtures), evaluate (the paper's grid search, cross-validation, runtime and
/// sampling-density studies), train (the final model file).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/options.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/learn/learner.hpp"
#include "gaitsweep/learn/model_file.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::pipeline {

/// The sweep's definition rebuilt from the database (the sweep's config and URDF texts).
/// Throws std::invalid_argument when the database holds no sweep or no robot.
config::Definition sweepDefinition(const store::Store& db);

/// Training data: one row per point. X = [z, w] (the learners' targets), P the spline
/// parameters (errors are reported in p).
struct Dataset {
  Eigen::MatrixXd K, X, P;
  Eigen::VectorXd cost;
  std::vector<std::int64_t> point_id, result_id;
  std::vector<std::vector<double>> collocation;  //!< per row: the added collocation times of its result
  std::vector<int> round;  //!< per row: the adaptive round that added its point (0: the initial grid)
  int nz = 0, nw = 0;
  int size() const { return static_cast<int>(K.rows()); }
  Dataset subset(const std::vector<int>& rows) const;
};
/// The curated training set (dataset rows kept) when curation has run, otherwise the best
/// result per point. Throws std::invalid_argument when fewer than 2 points have a result.
Dataset loadDataset(const store::Store& db, const config::Definition& problem, bool curated = true);

using Log = std::function<void(const std::string&)>;
/// Progress of a long stage: steps done of the total (called from the calling thread).
using ProgressFn = std::function<void(int done, int total)>;

// ---- curation --------------------------------------------------------------------------

struct CurateOptions {
  double cost_slack = 0.05;    //!< a candidate on the main branch may cost this much more (relative)
  /// Step 1 (continuity) also where the sweep ran neighbour seeding ([sweep.seeding]). Off by
  /// default: seeding moved points onto their neighbours' cheaper basins, and continuity moved
  /// them back within cost_slack (the paper's torque grid: 35 points switched, the kNN CV MSE
  /// 3.75e-4 → 4.88e-4, and the polish from the library's GPR ended within 0.5 % of the full
  /// solve at 180 of 200 points instead of 188).
  bool continuity_when_seeded = false;
  std::uint64_t seed = 1;
  int folds = 11;              //!< of the kNN cross-validation that decides whether dropping pays
  double edge = 0.3;           //!< its edge zone (see EvaluateOptions::edge)
};

struct CurationReport {
  int points = 0, components = 1, kept = 0, switched = 0, dropped = 0;
  bool continuity = true;  //!< whether step 1 ran (not on a seeded sweep, by default)
  double mse_before = 0.0, mse_after = 0.0;  //!< cross-validated kNN MSE in p
  std::string summary;
};

/// Chooses each point's result: the best one, moved to a start within cost_slack that continues
/// its neighbours smoothly; then branches (a Gaussian mixture separates the jumps in the slope
/// of z between neighbours): points off the largest branch take a start that joins it (within
/// cost_slack) or are dropped, if dropping them lowers the cross-validated error. Writes the dataset table and a
/// "curation" evaluation pair (before, after).
CurationReport curate(store::Store& db, const config::Definition& problem, const CurateOptions& options, const Log& log = {});

// ---- evaluation ------------------------------------------------------------------------

struct EvaluateOptions {
  int folds = 11;
  double edge = 0.3;  //!< test points within edge · interval of a task-space edge are excluded
  std::uint64_t seed = 1;
  std::vector<std::string> learners{"knn", "tree", "poly", "epssvr", "nusvr", "gpr"};
  bool quick = false;  //!< small grids (tests, smoke runs)
  std::vector<int> runtime_sizes{220, 110, 55, 28};
  std::vector<int> density_strides{1, 2, 3, 4};
  int threads = 0;  //!< threads for the evaluation's independent cells (settings, folds, scores); 0: all cores
  ProgressFn progress;  //!< steps: each learner's settings, its scored run and its density runs
  /// How each learner's setting, and then the learner that is trained and stored, are chosen:
  /// "mse", the lowest cross-validated MSE in p (the paper's); "violation", the lowest max dense
  /// violation of the cross-validated predictions (every setting scored with the NLP, as Table
  /// II scores the selected ones), so that a learner whose small errors in p break the dynamics
  /// (ε-SVR off a scattered library) is not the one a planner gets.
  std::string select = "mse";
};

/// The kinds of EvaluateOptions::select.
bool isSelection(const std::string& select);

struct LearnerResult {
  learn::LearnerSpec spec;
  double cv_mse = 0.0;
  double cv_max_violation_dense = 0.0;  //!< of its cross-validated predictions (NaN: not scored)
};

struct EvaluationReport {
  std::vector<store::EvaluationRow> rows;
  std::vector<LearnerResult> best;  //!< per learner, in options order
  LearnerResult overall;            //!< the selected one (EvaluateOptions::select)
  std::string selected_by = "mse";
};


/// Grid search with k-fold cross-validation, the runtime study and the sampling-density study;
/// replaces the evaluation rows (keeping curation's).
EvaluationReport evaluate(store::Store& db, const config::Definition& problem, const EvaluateOptions& options,
                          const Log& log = {});

// ---- training and export ---------------------------------------------------------------

/// Trains `spec` on the whole dataset and describes it as a model file.
struct TrainedModel {
  std::unique_ptr<learn::Learner> learner;
  learn::ModelInfo info;
};
TrainedModel train(const Dataset& data, const config::Definition& problem, const learn::LearnerSpec& spec, double cv_mse);

/// The selected setting of `kind`'s grid search in the evaluation rows, rebuilt from its
/// description: the grid's setting that describes itself so, or (GPR) the one whose likelihood
/// search found the fixed theta the evaluation recorded. None when there is no such row.
std::optional<learn::LearnerSpec> selectedSpec(const std::vector<store::EvaluationRow>& rows, const std::string& kind);

/// Cross-validated metrics of one learner setting.
struct CvResult {
  double mse = 0.0, optimality_loss = 0.0, max_violation = 0.0, max_violation_dense = 0.0;
  /// The median over the test points of max_violation_dense, and the share of test points
  /// whose max_violation_dense meets the problem's dense_tol (the worst one says little alone).
  double median_violation_dense = 0.0, dense_feasible_share = 0.0;
  int test_samples = 0;
  double train_samples = 0.0;  //!< mean over folds
};
struct CvPlan {
  std::vector<int> fold;       //!< fold of every point
  std::vector<bool> testable;  //!< outside the edge zone
  int folds = 0;
};
CvPlan planFolds(const Dataset& data, int folds, double edge, std::uint64_t seed);

/// The NLP scorer (collocation and dense-grid problems) of every testable dataset row, built
/// once (in parallel) for all the scored cross-validations of an evaluation.
class Scorers {
 public:
  Scorers(const Dataset& data, const config::Definition& problem, const CvPlan& plan, int threads = 0);
  ~Scorers();
  const gait::Scorer& at(int row) const;  //!< throws std::logic_error for a row that is not testable

 private:
  std::vector<std::unique_ptr<gait::Scorer>> by_row_;
};

/// The predictions of a cross-validation: every fold's model (trained on the other folds,
/// keeping every `stride`-th grid line along `axis` when axis >= 0) at the fold's testable
/// points, in order (folds ascending, rows ascending).
struct FoldPredictions {
  std::vector<int> row;  //!< dataset row of each prediction
  Eigen::MatrixXd x;     //!< the predictions [z, w], one row each
  double train_samples = 0.0;
  int folds_used = 0;
};
/// Folds are fitted on `threads` threads (0: all cores); the result does not depend on it.
FoldPredictions predictFolds(const Dataset& data, const CvPlan& plan, const learn::LearnerSpec& spec, int axis,
                             int stride, int threads);
/// MSE in p of the predictions and, with `scorers`, the NLP's optimality loss (mean) and
/// violations (max); sums run in prediction order, so threads do not change the numbers.
CvResult summarize(const Dataset& data, const config::Definition& problem, const FoldPredictions& predictions,
                   const Scorers* scorers, int threads);
/// MSE in p over the test points of every fold (each fold's model trained on the others).
/// axis −1: all training rows; 0/1: keep only every `stride`-th grid line along k_s / k_t
/// (the initial grid's lines: with stride > 1, points that adaptive rounds added are left out).
/// With `score`, every prediction is also scored with the NLP: optimality loss
/// (Γ(p̂) − Γ(p*)) / Γ(p*) (mean) and the largest constraint violation (max).
CvResult crossValidate(const Dataset& data, const config::Definition& problem, const CvPlan& plan, const learn::LearnerSpec& spec,
                       int axis = -1, int stride = 1, bool score = false);

}  // namespace gaitsweep::pipeline
