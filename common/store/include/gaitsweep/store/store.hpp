#pragma once
/// \file
/// The sweep database (SQLite, WAL): the only code that writes SQL. Everything the sweep
/// does is a row here, so that any stage resumes after a crash and a user can inspect it
/// with the sqlite3 shell. Schema (version kSchemaVersion) in the README.
///
/// Task life cycle: pending → leased (lease id, owner, expiry) → done | back to pending on
/// expiry (attempts + 1) | failed after max_attempts. A result is always stored; it counts
/// (marks its task done) only when it carries the task's current lease, so a stale or
/// duplicate result never counts twice.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace gaitsweep::store {

constexpr int kSchemaVersion = 2;

enum class TaskKind { kOptimize, kRefine };
const char* taskKindName(TaskKind kind);

/// One grid point to plan.
struct PlannedPoint {
  double ks = 0.0, kt = 0.0;
  std::vector<std::uint64_t> seeds;  //!< one optimize task per seed
};

/// A task handed to a worker.
struct Lease {
  std::int64_t task_id = 0;
  std::int64_t lease_id = 0;
  std::int64_t point_id = 0;
  TaskKind kind = TaskKind::kOptimize;
  double ks = 0.0, kt = 0.0;
  std::uint64_t seed = 0;
  std::vector<double> warm_p, warm_w;  //!< refine: the best start's p and w
};

/// A result as received from a worker.
struct ResultRecord {
  std::int64_t task_id = 0;
  std::int64_t lease_id = 0;
  std::string worker_id;
  std::string solver_status;
  double cost = 0.0, max_violation = 0.0, max_violation_dense = 0.0;
  int iterations = 0;
  double seconds = 0.0;
  std::vector<double> p, w;
  bool synthetic = false;
};

/// What happened to a recorded result.
enum class Intake {
  kCounted,   //!< current lease: the task is done
  kStale,     //!< stored, but the lease is no longer current (never counted twice)
  kRejected,  //!< stored with a reason; the task is unchanged
};

struct Progress {
  int points_total = 0;
  int tasks_total = 0, tasks_pending = 0, tasks_leased = 0, tasks_done = 0, tasks_failed = 0;
  int results_total = 0, results_converged = 0;
  int workers_total = 0;
};

struct BestRow {
  std::int64_t point_id = 0, result_id = 0;
  double ks = 0.0, kt = 0.0, cost = 0.0, max_violation = 0.0, max_violation_dense = 0.0;
  std::string kind;
  std::vector<double> p, w;
};

/// A converged, counted result of a point (curation's candidates).
struct CandidateRow {
  std::int64_t point_id = 0, result_id = 0;
  double ks = 0.0, kt = 0.0, cost = 0.0, max_violation_dense = 0.0;
  std::string kind;
  std::vector<double> p, w;
};

/// Curation's verdict for a point: the result it chose and whether it trains the learners.
struct DatasetRow {
  std::int64_t point_id = 0, result_id = 0;
  bool kept = true;
  int branch = 0;      //!< the mixture component (local-minimum branch) of the chosen result
  std::string reason;  //!< why it was chosen, kept or dropped
  // Read back joined with the point and the result:
  double ks = 0.0, kt = 0.0, cost = 0.0;
  std::vector<double> p, w;
};

/// One measured line of an evaluation study (NaN: not measured).
struct EvaluationRow {
  std::string study;    //!< curation, grid_search, cross_validation, runtime, density
  std::string learner;  //!< kind: knn, tree, poly, epssvr, nusvr, gpr
  std::string spec;     //!< hyperparameters, learn::describe()
  std::string axis;     //!< density: ks or kt
  double density = 1.0; //!< density: fraction of the grid's lines kept along axis
  int train_samples = 0, test_samples = 0;
  double mse = 0.0, optimality_loss = 0.0, max_violation = 0.0, max_violation_dense = 0.0;
  double predict_seconds = 0.0;  //!< per single-point prediction
  bool selected = false;         //!< grid search: the best setting of its learner
};

struct ModelRow {
  std::int64_t id = 0;
  std::string learner, spec;
  double cv_mse = 0.0;
  int train_samples = 0;
  std::string bytes;  //!< the model file
};

struct SweepInfo {
  std::int64_t id = 0;
  std::string config_text, config_hash, cost, solver;
  std::string urdf_text;  //!< the robot the sweep ran on ("" before schema version 2)
  bool completed = false;
};

class Store {
 public:
  /// Opens (creating if needed) a database; applies the schema; WAL mode. Throws
  /// std::invalid_argument naming the file when it is not a gaitsweep database of a
  /// supported schema version.
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  int schemaVersion() const;

  /// The sweep of this database: created on first use; on resume the config hash must
  /// match (throws otherwise, naming both hashes). Returns the sweep id.
  std::int64_t openSweep(const std::string& config_text, const std::string& config_hash,
                         const std::string& cost, const std::string& solver, double now);
  /// Inserts points and their optimize tasks once (idempotent on resume).
  void planTasks(std::int64_t sweep_id, const std::vector<PlannedPoint>& points);

  /// The oldest pending task, leased to `worker` until `expiry`.
  std::optional<Lease> leaseNext(const std::string& worker, double now, double expiry);
  /// Extends a current lease; false when the lease is no longer current.
  bool renewLease(std::int64_t task_id, std::int64_t lease_id, double expiry);
  /// Leases past their expiry go back to pending (attempts + 1) or, at max_attempts, fail
  /// with a reason. Returns how many expired.
  int expireLeases(double now, int max_attempts);

  /// Stores a result (always) and counts it when its lease is current. `reject_reason`
  /// non-empty stores it as rejected. For a counted optimize result, queues the point's
  /// refine task once every optimize task of the point is done or failed.
  Intake recordResult(const ResultRecord& r, double now, const std::string& reject_reason = "");

  void touchWorker(const std::string& id, const std::string& host, int pid,
                   const std::string& version, double now);
  /// A sign of life of a known worker (its heartbeats).
  void workerSeen(const std::string& id, double now);
  int workersSeenSince(double since) const;

  Progress progress() const;
  /// Counted results received at or after `since` (throughput).
  int resultsSince(double since) const;
  std::vector<BestRow> bestPerPoint() const;
  /// Every converged, counted result with its point (ordered by point, then result).
  std::vector<CandidateRow> convergedResults() const;
  /// Replaces curation's verdicts (one row per point), in one transaction.
  void replaceDataset(const std::vector<DatasetRow>& rows, double now);
  std::vector<DatasetRow> dataset() const;
  /// Replaces the evaluation tables' rows, in one transaction.
  void replaceEvaluations(const std::vector<EvaluationRow>& rows, double now);
  std::vector<EvaluationRow> evaluations() const;
  std::int64_t saveModel(const ModelRow& m, double now);
  std::optional<ModelRow> latestModel() const;
  std::optional<SweepInfo> sweep() const;
  /// Stores the sweep's URDF text once (later stages rebuild the problem from the database).
  void recordRobot(std::int64_t sweep_id, const std::string& urdf_text);
  /// True when no task is pending or leased.
  bool complete() const;
  void markComplete(std::int64_t sweep_id, double now);

  /// Groups the writes of several calls into one transaction (batched commits).
  void begin();
  void commit();

 private:
  void exec(const char* sql);
  sqlite3* db_ = nullptr;
  std::string path_;
  int depth_ = 0;
  std::int64_t next_lease_ = 0;  //!< next lease id (read from the database on first use)
};

}  // namespace gaitsweep::store
