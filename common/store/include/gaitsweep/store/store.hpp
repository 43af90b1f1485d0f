#pragma once
/// \file
/// The sweep database (SQLite, WAL): the only code that writes SQL. Everything the sweep
/// does is a row here, so that any stage resumes after a crash and a user can inspect it
/// with the sqlite3 shell. Schema (version kSchemaVersion) in the README.
///
/// Task life cycle: pending → leased (random lease id, owner, expiry) → done | back to
/// pending when the lease lapses | failed after max_attempts charged lapses (or by a
/// rejected result). A lease is valid only from its owner; a result counts (marks its task
/// done) only when it carries the task's current lease and comes from its owner. A late
/// result of a lapsed lease is stored once as stale (never counted); anything else is not
/// stored at all (the caller counts it in `dropped_message`).
///
/// One writer per database: a Store opened for writing holds an OS lock (flock on
/// `<db>.lock`, released when the process dies) and refuses a second writer by naming the
/// holder. A Store opened read-only never creates, converts or writes the file.
///
/// Transactions roll back on any exception: a failure inside a begin()/commit() batch
/// rolls back the whole batch.

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

struct sqlite3;

namespace gaitsweep::store {

constexpr int kSchemaVersion = 7;

/// Seconds since the epoch: the clock of every time the database keeps.
double now();

/// The solver status whose results count as converged (gait::statusName of a success; a test
/// keeps the two equal).
constexpr const char* kConvergedStatus = "success";

/// A fault of the database file or of its disk (full, I/O error, deleted while open); the
/// message names the file. Bad input (a foreign file, a held lock) is std::invalid_argument.
struct StoreError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class Access {
  kWrite,  //!< creates the database when missing, migrates it, holds the writer lock
  kRead,   //!< read-only: never creates, converts or writes the file; no lock
};

enum class TaskKind { kOptimize, kRefine, kRollout };
const char* taskKindName(TaskKind kind);

/// What makes a sweep itself: resuming with another config or another robot is refused.
struct SweepIdentity {
  std::string config_text, config_hash;  //!< the TOML and its hash
  std::string urdf_text, urdf_hash;      //!< the robot and its hash
  std::string cost, solver;
};

/// One grid point to plan.
struct PlannedPoint {
  double ks = 0.0, kt = 0.0;
  std::vector<std::uint64_t> seeds;  //!< one optimize task per seed
};

/// A task handed to a worker.
struct Lease {
  std::int64_t task_id = 0;
  std::uint64_t lease_id = 0;  //!< random, never 0
  TaskKind kind = TaskKind::kOptimize;
  double ks = 0.0, kt = 0.0;
  std::uint64_t seed = 0;
  std::vector<double> warm_p, warm_w;  //!< refine: the best start's p and w
  std::vector<double> warm_collocation;  //!< refine: the added collocation times it was solved on
  // Rollout: the gait, the steps and the settings (canonical [rollout] TOML).
  std::vector<double> gait_p, gait_w;
  int steps = 0;
  std::string settings_toml;
  bool want_log = false;  //!< send the ZMP-tracking log back (RolloutRecord::log)
};

/// One rollout of the validation, as planned (task kind rollout).
struct RolloutPlan {
  std::string key;  //!< what it walks, unique per settings (e.g. "optimal point 7"): a resume adds it once
  double ks = 0.0, kt = 0.0;
  std::optional<std::int64_t> point_id;  //!< the grid point (none off the grid)
  std::string source;                    //!< "optimal" or "predicted"
  std::string learner, spec;             //!< predicted: the model that predicted it
  int steps = 10;
  std::vector<double> p, w;              //!< the gait
  bool log = false;                      //!< keep its ZMP-tracking log (table rollout_log; the report's Fig. 7)
};

/// The columns of a rollout log's rows (RolloutRecord::log, rollout_log.data; the wire's
/// RolloutOutcome.log has the same rows).
constexpr const char* kRolloutLogColumns = "t_s,zmp_plan_x_m,cop_sim_x_m";

/// A rollout's outcome as a worker reports it.
struct RolloutRecord {
  bool walked = false;
  std::optional<double> fell_at_s;  //!< when it fell
  std::string cause;                //!< pitch, height, contact, slip, touchdown, or "" (walked)
  double max_base_x_error = 0.0, max_base_height_error = 0.0, max_pitch_error = 0.0, max_slip = 0.0,
         max_touchdown_error = 0.0, cop_rms = 0.0, cop_max = 0.0, max_torque_ratio = 0.0,
         saturated_fraction = 0.0, realtime_factor = 0.0;
  /// When the request asked for it: rows of kRolloutLogColumns (x relative to the stance
  /// foot; NaN where unloaded), one every log_dt_s, and the sole's edges (m, foot frame).
  std::vector<double> log;
  double log_dt_s = 0.0, sole_heel_x = 0.0, sole_toe_x = 0.0;
};

/// A stored rollout log with its rollout.
struct RolloutLogRow {
  std::int64_t rollout_id = 0;
  double ks = 0.0, kt = 0.0;
  std::string source, learner, cause;
  bool walked = false;
  double dt_s = 0.0, sole_heel_x = 0.0, sole_toe_x = 0.0;
  std::vector<double> data;  //!< rows of kRolloutLogColumns
};

/// A row of the rollout table.
struct RolloutRow {
  std::int64_t id = 0, task_id = 0;
  double ks = 0.0, kt = 0.0;
  std::optional<std::int64_t> point_id;
  std::string source, learner, spec, settings_hash, worker_id;
  int steps = 0;
  double seconds = 0.0;
  RolloutRecord outcome;
};

/// A row of the view rollout_summary.
struct RolloutSummaryRow {
  std::string source, learner, settings_hash;
  int rollouts = 0, walked = 0;
  double success_rate = 0.0;
};

/// A lease that lapsed (its owner stopped renewing it).
struct Lapsed {
  std::int64_t task_id = 0;
  std::string owner;
  bool charged = false;  //!< counted as an attempt (the owner's oldest lease: the one it ran)
  bool failed = false;   //!< the task failed for good
};

/// A result as received from a worker.
struct ResultRecord {
  std::int64_t task_id = 0;
  std::uint64_t lease_id = 0;
  std::string worker_id;  //!< the sender (its routing id): must own the lease
  std::string solver_status;
  double cost = 0.0, max_violation = 0.0, max_violation_dense = 0.0;
  int iterations = 0;
  double seconds = 0.0;
  std::vector<double> p, w;
  std::vector<double> collocation;  //!< the added collocation times (normalized) it was solved on
  bool synthetic = false;
  std::optional<RolloutRecord> rollout;  //!< the outcome of a rollout task (required for one, refused otherwise)
};

/// What happened to a received result.
enum class Intake {
  kCounted,   //!< from the owner of the current lease: the task is done
  kStale,     //!< from the owner of a lapsed lease: stored once, never counted
  kRejected,  //!< from the owner, but invalid: stored without payload, the lease ends
  kDropped,   //!< not from an owner (unknown task or lease, another sender, a duplicate): not stored
};
const char* intakeName(Intake intake);

struct IntakeOutcome {
  Intake intake = Intake::kDropped;
  std::string reason;  //!< why it was rejected or dropped
};

/// A task that failed for good.
struct FailedTask {
  std::int64_t task_id = 0;
  double ks = 0.0, kt = 0.0;
  std::string kind;
  int attempts = 0;
  std::string reason;
};

/// Tasks of the sweep (optimize and refine) and, apart, the validation's rollouts.
struct Progress {
  int points_total = 0;
  int tasks_total = 0, tasks_pending = 0, tasks_leased = 0, tasks_done = 0, tasks_failed = 0;
  int rollouts_total = 0, rollouts_pending = 0, rollouts_leased = 0, rollouts_done = 0, rollouts_failed = 0;
  int rollouts_walked = 0;
  int results_total = 0, results_converged = 0;
  int workers_total = 0;
};

struct BestRow {
  std::int64_t point_id = 0, result_id = 0;
  double ks = 0.0, kt = 0.0, cost = 0.0, max_violation = 0.0, max_violation_dense = 0.0;
  std::string kind;
  std::vector<double> p, w;
  std::vector<double> collocation;  //!< the added collocation times it was solved on (empty: none, or unknown)
};

/// The best-result order, one rule for the view best_per_point, the refine hand-off and
/// curation: among a point's counted, converged results the lowest cost wins, where a refined
/// result's cost counts kRefineSlack (relative) less: a refine replaces its start only when it
/// is not worse (beyond solver noise: refines end 1e-11 dearer or cheaper), never when it ended
/// in a dearer local minimum. Ties go to the refined result, then to the older row. (The SQL:
/// ORDER BY cost / (1 + slack if refine), kind = 'refine' DESC, id.) Costs are >= 0.
constexpr double kRefineSlack = 1e-6;
bool betterResult(double cost_a, bool refine_a, std::int64_t id_a, double cost_b, bool refine_b, std::int64_t id_b);

/// A converged, counted result of a point (curation's candidates).
struct CandidateRow {
  std::int64_t point_id = 0, result_id = 0;
  double ks = 0.0, kt = 0.0, cost = 0.0, max_violation_dense = 0.0;
  std::string kind;
  std::vector<double> p, w;
};

/// A converged, counted result of a point's own task (optimize or refine), by start index:
/// what neighbour seeding reads to tell which points' best fell in which round.
struct StartCost {
  std::int64_t point_id = 0, result_id = 0;
  TaskKind kind = TaskKind::kOptimize;
  int start_index = 0;
  double cost = 0.0;
};

/// A refine task to plan: solve point_id again, from result warm_start_result (typically
/// another point's best: neighbour seeding), as its refine start start_index (≥ 1; 0 is the
/// refine of the point's own best start).
struct PlannedRefine {
  std::int64_t point_id = 0;
  int start_index = 1;
  std::int64_t warm_start_result = 0;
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
  std::vector<double> collocation;  //!< of the chosen result (empty: none, or unknown)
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
  std::string urdf_hash;  //!< its hash ("" before schema version 3)
  bool completed = false;
};

/// A grid point's tasks and results (the report's and the dashboard's per-point view).
struct PointSummary {
  std::int64_t point_id = 0;
  double ks = 0.0, kt = 0.0;
  int starts = 0;                    //!< optimize tasks
  int done = 0, failed = 0, open = 0; //!< optimize and refine tasks done, failed, pending or leased
  int converged = 0;                 //!< converged, counted results
  std::optional<double> best_cost;   //!< of best_per_point (none: no converged result yet)
  std::string origin = "grid";       //!< grid, or adaptive (added by an adaptive round)
  int round = 0;                     //!< the adaptive round that added it (0: the grid)
};

/// A planned task point (table point).
struct PointRow {
  std::int64_t id = 0;
  int idx = 0;  //!< its index in the sweep: grid points first, then the rounds' in order
  double ks = 0.0, kt = 0.0;
  std::string origin;  //!< grid or adaptive
  int round = 0;       //!< 0 for the grid
};

/// One adaptive round (table adaptive_round): the model the round fitted on the points done so
/// far, its predictions' dense violation at the held-out candidates, and the points it added.
/// A row that adds no point records why the rounds ended (stop_reason).
struct AdaptiveRoundRow {
  int round = 0;  //!< 1, 2, ...
  double planned_at = 0.0;
  std::string criterion, learner;
  int training_points = 0;  //!< points with a best result the model was fitted on
  int held_out_points = 0;  //!< candidates whose predictions were scored
  std::optional<double> held_out_max_violation, held_out_median_violation;
  int points = 0;           //!< task points added
  std::string stop_reason;  //!< rounds, budget, target, no_candidate ("" while rounds may follow)
};

/// A counted result's time (solve-time histogram, throughput).
struct ResultTime {
  std::string kind;  //!< optimize or refine
  std::string worker_id;
  bool converged = false;
  double seconds = 0.0, received_at = 0.0;
};

/// A row of the worker table.
struct WorkerRow {
  std::string id, host, version;
  int pid = 0;
  double first_seen = 0.0, last_seen = 0.0;
  int tasks_done = 0;
};

/// Messages the coordinator dropped, by reason (a bounded summary: one row per reason).
struct DroppedCount {
  std::string reason;
  long long count = 0;
  double last_at = 0.0;
  std::string last_peer;
};

class Store {
 public:
  /// Opens a database. kWrite creates it when the path does not exist, applies and migrates
  /// the schema (WAL mode) and takes the writer lock; kRead opens an existing gaitsweep
  /// database of this schema version without writing anything. Throws std::invalid_argument
  /// naming the file when it is missing (kRead), empty, not a gaitsweep database, of another
  /// schema version, or held by another writer (naming host and pid).
  explicit Store(const std::string& path, Access access = Access::kWrite);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  const std::string& path() const { return path_; }
  int schemaVersion() const;

  /// The sweep of this database: created on first use; on resume the config hash and the
  /// URDF hash must match (throws std::invalid_argument otherwise, naming both hashes).
  std::int64_t openSweep(const SweepIdentity& identity, double now);
  /// Inserts points and their optimize tasks once (idempotent on resume).
  void planTasks(std::int64_t sweep_id, const std::vector<PlannedPoint>& points);

  /// The oldest pending task, leased to `owner` until `expiry` under `lease_id` (the caller
  /// draws it at random: lease ids must be unguessable; never 0).
  std::optional<Lease> leaseNext(const std::string& owner, double now, double expiry, std::uint64_t lease_id);
  /// Extends the listed leases that `owner` holds; returns the listed ones it does not hold
  /// (they lapsed, or were never its own).
  std::vector<std::uint64_t> renewLeases(const std::string& owner, const std::vector<std::uint64_t>& lease_ids,
                                         double expiry);
  /// Every current lease expires no earlier than `expiry` (a restarted coordinator gives the
  /// workers of its predecessor time to come back).
  void extendLeases(double expiry);
  /// Leases past their expiry lapse: back to pending, or failed at max_attempts. Only the
  /// owner's oldest lapsed lease is charged an attempt (a worker runs its leases in order;
  /// the rest were only queued).
  std::vector<Lapsed> expireLeases(double now, int max_attempts);
  /// Current leases per owner.
  std::vector<std::pair<std::string, int>> leasesByOwner() const;

  /// Takes a result (see Intake). `reject_reason` non-empty marks an owner's result invalid:
  /// its lease ends and costs an attempt (failed at `max_attempts`). For a counted optimize
  /// result, queues the point's refine task once every optimize task of the point is done or
  /// failed.
  IntakeOutcome recordResult(const ResultRecord& r, double now, const std::string& reject_reason = "",
                             int max_attempts = 3);
  /// Adds to the bounded summary of dropped messages.
  void addDropped(const std::string& reason, long long count, const std::string& last_peer, double now);
  std::vector<DroppedCount> dropped() const;

  void touchWorker(const std::string& id, const std::string& host, int pid,
                   const std::string& version, double now);
  /// A sign of life of a known worker (its heartbeats).
  void workerSeen(const std::string& id, double now);
  int workersSeenSince(double since) const;

  Progress progress() const;
  /// Counted results received at or after `since` (throughput).
  int resultsSince(double since) const;
  /// The same per worker id (those with none are left out).
  std::vector<std::pair<std::string, int>> resultsByWorkerSince(double since) const;
  std::vector<BestRow> bestPerPoint() const;
  /// Every grid point with its task and result counts, in point order.
  std::vector<PointSummary> pointSummaries() const;
  /// Every counted optimize or refine result's solve time, oldest first.
  std::vector<ResultTime> resultTimes() const;
  std::vector<WorkerRow> workers() const;
  /// Every converged, counted result with its point (ordered by point, then result).
  std::vector<CandidateRow> convergedResults() const;
  /// Every converged, counted optimize or refine result (no p or w), by point and result id.
  std::vector<StartCost> convergedStarts() const;
  /// The largest start index of the refine tasks (0 when none has another than the own refine's).
  int maxRefineStart() const;
  /// Adds the refine tasks not planned yet (one per point and start index; a planned one is
  /// kept as it is) and reopens the sweep when any was added. Returns how many were added.
  /// Throws std::invalid_argument for a start index below 1 or a warm start that is no
  /// converged result.
  int planRefines(std::int64_t sweep_id, const std::vector<PlannedRefine>& tasks);
  /// Replaces curation's verdicts (one row per point), in one transaction.
  void replaceDataset(const std::vector<DatasetRow>& rows, double now);
  std::vector<DatasetRow> dataset() const;
  /// Replaces the evaluation tables' rows, in one transaction.
  void replaceEvaluations(const std::vector<EvaluationRow>& rows, double now);
  std::vector<EvaluationRow> evaluations() const;
  std::int64_t saveModel(const ModelRow& m, double now);
  std::optional<ModelRow> latestModel() const;
  std::optional<SweepInfo> sweep() const;
  /// True when no task is pending or leased (the sweep has finished, maybe with failures).
  /// Every planned point of the sweep, by index.
  std::vector<PointRow> points() const;
  std::vector<AdaptiveRoundRow> adaptiveRounds() const;
  /// Plans one adaptive round in one transaction: its row and its points (origin 'adaptive',
  /// indexes after the sweep's last), one optimize task per seed; reopens the sweep when it adds
  /// points. Returns the first new point's index (the seeds' point index is idx = that + j).
  /// A round that already added points is refused (std::logic_error): a resume never plans a
  /// round twice. A row of the same round that added nothing (why the rounds ended) is replaced.
  int planRound(std::int64_t sweep_id, const AdaptiveRoundRow& row, const std::vector<PlannedPoint>& points);
  bool complete() const;
  void markComplete(std::int64_t sweep_id, double now);

  /// The tasks that failed for good, oldest first.
  std::vector<FailedTask> failedTasks() const;
  /// Puts every failed task (or only `task_id`) back to pending with its attempts reset, and
  /// marks the sweep unfinished. Returns how many; throws std::invalid_argument for a task id
  /// that does not exist or has not failed.
  int retryFailed(std::optional<std::int64_t> task_id = std::nullopt);
  /// A sweep that requires dense feasibility (the config's dense_tol): results stored before
  /// collocations were recorded (collocation NULL) count as converged only where their
  /// max_violation_dense is at most `dense_tol`. Returns how many stopped counting as converged.
  int requireDense(double dense_tol);

  /// Plans the validation's rollouts under the settings `settings_hash` (its TOML kept in
  /// rollout_settings): each plan key once per settings, so a resumed validation adds nothing
  /// twice. Pending rollouts of other settings are withdrawn (those leased still report).
  /// Returns how many were added.
  int planRollouts(const std::string& settings_hash, const std::string& settings_toml,
                   const std::vector<RolloutPlan>& plans, double now);
  /// Every row of the rollout table, oldest first.
  std::vector<RolloutRow> rollouts() const;
  std::vector<RolloutSummaryRow> rolloutSummary() const;
  /// The stored ZMP-tracking logs, oldest first.
  std::vector<RolloutLogRow> rolloutLogs() const;

  /// Throws StoreError when the database file was deleted, moved or replaced since it was
  /// opened (writes would go to a file nobody can open again).
  void checkFile() const;

  /// Groups the writes of several calls into one transaction (batched commits). A failure
  /// inside rolls back the whole batch: call rollback() and the pending commit() throws.
  void begin();
  void commit();
  /// Rolls back the open transaction (all levels); never throws.
  void rollback() noexcept;

 private:
  void exec(const char* sql);
  void openForWriting();
  void openForReading();
  void migrate(int from);
  /// recordResult() for a rollout task (its lease already checked).
  IntakeOutcome recordRollout(const ResultRecord& r, int attempts, bool holder, const std::string& reject_reason,
                              double now, int max_attempts);
  sqlite3* db_ = nullptr;
  std::string path_;
  Access access_;
  int lock_fd_ = -1;             //!< the writer lock (flock), -1 when read-only
  int depth_ = 0;
  bool aborted_ = false;         //!< the open batch was rolled back
  std::int64_t next_seq_ = 0;    //!< next lease sequence number (read on first use)
};

}  // namespace gaitsweep::store
