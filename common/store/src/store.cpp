#include "gaitsweep/store/store.hpp"

#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <unordered_map>

#include <sqlite3.h>

namespace gaitsweep::store {
namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS sweep (
  id INTEGER PRIMARY KEY,
  config_text TEXT NOT NULL,
  config_hash TEXT NOT NULL,
  cost TEXT NOT NULL,
  solver TEXT NOT NULL,
  created_at REAL NOT NULL,
  completed_at REAL,
  urdf_text TEXT
);
CREATE TABLE IF NOT EXISTS point (
  id INTEGER PRIMARY KEY,
  sweep_id INTEGER NOT NULL REFERENCES sweep(id),
  idx INTEGER NOT NULL,
  ks REAL NOT NULL,
  kt REAL NOT NULL,
  UNIQUE (sweep_id, idx)
);
CREATE TABLE IF NOT EXISTS task (
  id INTEGER PRIMARY KEY,
  point_id INTEGER NOT NULL REFERENCES point(id),
  kind TEXT NOT NULL CHECK (kind IN ('optimize', 'refine')),
  start_index INTEGER NOT NULL,
  seed INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('pending', 'leased', 'done', 'failed')),
  attempts INTEGER NOT NULL DEFAULT 0,
  lease_id INTEGER,
  lease_owner TEXT,
  lease_expiry REAL,
  warm_start_result INTEGER,
  result_id INTEGER,
  failure_reason TEXT,
  UNIQUE (point_id, kind, start_index)
);
CREATE INDEX IF NOT EXISTS task_by_status ON task (status, id);
CREATE INDEX IF NOT EXISTS task_by_lease ON task (lease_id);
CREATE TABLE IF NOT EXISTS result (
  id INTEGER PRIMARY KEY,
  task_id INTEGER NOT NULL,
  lease_id INTEGER,
  worker_id TEXT,
  solver_status TEXT NOT NULL,
  converged INTEGER NOT NULL,
  cost REAL,
  max_violation REAL,
  max_violation_dense REAL,
  iterations INTEGER,
  seconds REAL,
  p BLOB,
  w BLOB,
  synthetic INTEGER NOT NULL DEFAULT 0,
  counted INTEGER NOT NULL,
  rejected_reason TEXT,
  received_at REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS result_by_task ON result (task_id);
CREATE TABLE IF NOT EXISTS worker (
  id TEXT PRIMARY KEY,
  host TEXT,
  pid INTEGER,
  version TEXT,
  first_seen REAL NOT NULL,
  last_seen REAL NOT NULL,
  tasks_done INTEGER NOT NULL DEFAULT 0
);
CREATE VIEW IF NOT EXISTS progress AS
  SELECT kind, status, COUNT(*) AS tasks FROM task GROUP BY kind, status;
CREATE VIEW IF NOT EXISTS best_per_point AS
  SELECT pt.id AS point_id, pt.ks AS ks, pt.kt AS kt, r.cost AS cost,
         r.max_violation AS max_violation, r.max_violation_dense AS max_violation_dense,
         r.id AS result_id, t.kind AS kind
  FROM point pt
  JOIN result r ON r.id = (
    SELECT r2.id FROM result r2 JOIN task t2 ON t2.id = r2.task_id
    WHERE t2.point_id = pt.id AND r2.counted = 1 AND r2.converged = 1
    ORDER BY (t2.kind = 'refine') DESC, r2.cost ASC, r2.id ASC LIMIT 1)
  JOIN task t ON t.id = r.task_id;
CREATE TABLE IF NOT EXISTS dataset (
  point_id INTEGER PRIMARY KEY REFERENCES point(id),
  result_id INTEGER NOT NULL REFERENCES result(id),
  kept INTEGER NOT NULL,
  branch INTEGER,
  reason TEXT NOT NULL,
  curated_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS evaluation (
  id INTEGER PRIMARY KEY,
  study TEXT NOT NULL,
  learner TEXT NOT NULL,
  spec TEXT NOT NULL,
  axis TEXT,
  density REAL,
  train_samples INTEGER,
  test_samples INTEGER,
  mse REAL,
  optimality_loss REAL,
  max_violation REAL,
  max_violation_dense REAL,
  predict_seconds REAL,
  selected INTEGER NOT NULL DEFAULT 0,
  created_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS model (
  id INTEGER PRIMARY KEY,
  learner TEXT NOT NULL,
  spec TEXT NOT NULL,
  cv_mse REAL,
  train_samples INTEGER NOT NULL,
  bytes BLOB NOT NULL,
  created_at REAL NOT NULL
);
CREATE VIEW IF NOT EXISTS training_set AS
  SELECT d.point_id AS point_id, pt.ks AS ks, pt.kt AS kt, d.result_id AS result_id, r.cost AS cost,
         d.branch AS branch, d.reason AS reason
  FROM dataset d JOIN point pt ON pt.id = d.point_id JOIN result r ON r.id = d.result_id
  WHERE d.kept = 1;
)sql";

/// Prepared statements are kept per connection and SQL text (the text literals of this file),
/// so that the hot path does not parse SQL again.
struct StatementCache {
  std::unordered_map<const char*, sqlite3_stmt*> statements;
  ~StatementCache() {
    for (auto& [sql, stmt] : statements) sqlite3_finalize(stmt);
  }
};
/// Connections live in different threads (one Store per thread): the map of caches is
/// guarded; each connection's own cache is used by its thread only.
std::mutex& cachesMutex() {
  static std::mutex m;
  return m;
}
std::unordered_map<sqlite3*, StatementCache>& caches() {
  static std::unordered_map<sqlite3*, StatementCache> c;
  return c;
}
StatementCache& cacheOf(sqlite3* db) {
  const std::lock_guard<std::mutex> lock(cachesMutex());
  return caches()[db];
}
void dropCache(sqlite3* db) {
  const std::lock_guard<std::mutex> lock(cachesMutex());
  caches().erase(db);
}

/// A prepared statement with positional binds; reset (not finalized) on destruction.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    sqlite3_stmt*& cached = cacheOf(db).statements[sql];
    if (!cached && sqlite3_prepare_v2(db, sql, -1, &cached, nullptr) != SQLITE_OK) {
      cached = nullptr;
      throw std::runtime_error(std::string("store: ") + sqlite3_errmsg(db) + " in: " + sql);
    }
    stmt_ = cached;
  }
  ~Stmt() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, double v) { return check(sqlite3_bind_double(stmt_, i, v)); }
  Stmt& bind(int i, std::int64_t v) { return check(sqlite3_bind_int64(stmt_, i, v)); }
  Stmt& bind(int i, int v) { return check(sqlite3_bind_int(stmt_, i, v)); }
  Stmt& bind(int i, const std::string& v) {
    return check(sqlite3_bind_text(stmt_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  sqlite3_stmt* raw() { return stmt_; }
  Stmt& bindNull(int i) { return check(sqlite3_bind_null(stmt_, i)); }
  Stmt& bind(int i, const std::vector<double>& v) {
    return check(sqlite3_bind_blob(stmt_, i, v.data(), static_cast<int>(v.size() * sizeof(double)),
                                   SQLITE_TRANSIENT));
  }
  /// True while there is a row.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw std::runtime_error(std::string("store: ") + sqlite3_errmsg(db_));
  }
  double real(int c) const { return sqlite3_column_double(stmt_, c); }
  std::int64_t integer(int c) const { return sqlite3_column_int64(stmt_, c); }
  bool isNull(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(stmt_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  std::vector<double> doubles(int c) const {
    const int bytes = sqlite3_column_bytes(stmt_, c);
    std::vector<double> v(bytes / sizeof(double));
    if (bytes > 0) std::memcpy(v.data(), sqlite3_column_blob(stmt_, c), v.size() * sizeof(double));
    return v;
  }

 private:
  Stmt& check(int rc) {
    if (rc != SQLITE_OK) throw std::runtime_error(std::string("store: ") + sqlite3_errmsg(db_));
    return *this;
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

/// RAII transaction that joins an enclosing begin()/commit() batch.
class Tx {
 public:
  explicit Tx(Store& s) : s_(s) { s_.begin(); }
  ~Tx() {
    if (!done_) {
      try {
        s_.commit();
      } catch (...) {
      }
    }
  }
  void commit() {
    done_ = true;
    s_.commit();
  }

 private:
  Store& s_;
  bool done_ = false;
};

void maybeQueueRefine(sqlite3* db, std::int64_t point_id) {
  Stmt open(db,
            "SELECT COUNT(*) FROM task WHERE point_id = ?1 AND kind = 'optimize' "
            "AND status NOT IN ('done', 'failed')");
  open.bind(1, point_id).step();
  if (open.integer(0) > 0) return;
  Stmt best(db,
            "SELECT r.id FROM result r JOIN task t ON t.id = r.task_id WHERE t.point_id = ?1 "
            "AND t.kind = 'optimize' AND r.counted = 1 AND r.converged = 1 "
            "ORDER BY r.cost ASC, r.id ASC LIMIT 1");
  if (!best.bind(1, point_id).step()) return;  // no converged start: nothing to refine
  Stmt insert(db,
              "INSERT OR IGNORE INTO task (point_id, kind, start_index, seed, status, "
              "warm_start_result) VALUES (?1, 'refine', 0, 0, 'pending', ?2)");
  insert.bind(1, point_id).bind(2, best.integer(0)).step();
}

}  // namespace

const char* taskKindName(TaskKind kind) {
  return kind == TaskKind::kOptimize ? "optimize" : "refine";
}

Store::Store(const std::string& path) : path_(path) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw std::invalid_argument("database '" + path + "': cannot open: " + why);
  }
  sqlite3_busy_timeout(db_, 5000);
  try {
    exec("PRAGMA journal_mode = WAL");
    exec("PRAGMA synchronous = NORMAL");  // WAL: durable against a killed process
    // Checkpoints (the only fsyncs with synchronous = NORMAL) every ~40 MB of log, not 4 MB.
    exec("PRAGMA wal_autocheckpoint = 10000");
    exec("PRAGMA cache_size = -65536");
    exec("PRAGMA foreign_keys = ON");
    // Refuse a foreign database before touching it.
    Stmt tables(db_, "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table'");
    tables.step();
    const bool empty = tables.integer(0) == 0;
    Stmt has_version(db_,
                     "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = "
                     "'schema_version'");
    has_version.step();
    if (!empty && has_version.integer(0) == 0)
      throw std::invalid_argument("database '" + path +
                                  "' is not a gaitsweep database (no schema_version table)");
    exec("BEGIN IMMEDIATE");
    exec(kSchema);
    Stmt version(db_, "SELECT version FROM schema_version");
    if (!version.step()) {
      exec(("INSERT INTO schema_version (version) VALUES (" + std::to_string(kSchemaVersion) + ")")
               .c_str());
    } else if (version.integer(0) == 1) {
      // Version 2 only adds tables and a view (created above): the migration is the bump.
      exec("ALTER TABLE sweep ADD COLUMN urdf_text TEXT");
      exec("UPDATE schema_version SET version = 2");
    } else if (version.integer(0) != kSchemaVersion) {
      exec("ROLLBACK");
      throw std::invalid_argument("database '" + path + "' has schema version " +
                                  std::to_string(version.integer(0)) + "; this build reads " +
                                  std::to_string(kSchemaVersion));
    }
    exec("COMMIT");
  } catch (const std::exception& e) {
    dropCache(db_);
    sqlite3_close(db_);
    db_ = nullptr;
    const std::string what = e.what();
    if (what.rfind("database '", 0) == 0) throw;
    throw std::invalid_argument("database '" + path + "': " + what);
  }
}

Store::~Store() {
  if (!db_) return;
  dropCache(db_);  // finalizes the cached statements
  sqlite3_close(db_);
}

void Store::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string why = err ? err : "unknown error";
    sqlite3_free(err);
    throw std::runtime_error("store: " + why);
  }
}

void Store::begin() {
  if (depth_++ == 0) exec("BEGIN IMMEDIATE");
}

void Store::commit() {
  if (depth_ == 0) throw std::logic_error("store: commit() without begin()");
  if (--depth_ == 0) exec("COMMIT");
}

int Store::schemaVersion() const {
  Stmt s(db_, "SELECT version FROM schema_version");
  return s.step() ? static_cast<int>(s.integer(0)) : 0;
}

std::int64_t Store::openSweep(const std::string& config_text, const std::string& config_hash,
                              const std::string& cost, const std::string& solver, double now) {
  Tx tx(*this);
  Stmt find(db_, "SELECT id, config_hash FROM sweep ORDER BY id LIMIT 1");
  if (find.step()) {
    if (find.text(1) != config_hash)
      throw std::invalid_argument("database '" + path_ + "' holds a sweep of config hash " +
                                  find.text(1) + ", not " + config_hash +
                                  "; use a new database for a changed config");
    return find.integer(0);
  }
  Stmt insert(db_,
              "INSERT INTO sweep (config_text, config_hash, cost, solver, created_at) VALUES "
              "(?1, ?2, ?3, ?4, ?5)");
  insert.bind(1, config_text).bind(2, config_hash).bind(3, cost).bind(4, solver).bind(5, now).step();
  const std::int64_t id = sqlite3_last_insert_rowid(db_);
  tx.commit();
  return id;
}

void Store::planTasks(std::int64_t sweep_id, const std::vector<PlannedPoint>& points) {
  Tx tx(*this);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const PlannedPoint& p = points[i];
    Stmt insert(db_, "INSERT OR IGNORE INTO point (sweep_id, idx, ks, kt) VALUES (?1, ?2, ?3, ?4)");
    insert.bind(1, sweep_id).bind(2, static_cast<std::int64_t>(i)).bind(3, p.ks).bind(4, p.kt).step();
    Stmt id(db_, "SELECT id FROM point WHERE sweep_id = ?1 AND idx = ?2");
    id.bind(1, sweep_id).bind(2, static_cast<std::int64_t>(i)).step();
    const std::int64_t pid = id.integer(0);
    for (std::size_t k = 0; k < p.seeds.size(); ++k) {
      Stmt t(db_,
             "INSERT OR IGNORE INTO task (point_id, kind, start_index, seed, status) VALUES "
             "(?1, 'optimize', ?2, ?3, 'pending')");
      t.bind(1, pid).bind(2, static_cast<std::int64_t>(k))
          .bind(3, static_cast<std::int64_t>(p.seeds[k]))
          .step();
    }
  }
  tx.commit();
}

std::optional<Lease> Store::leaseNext(const std::string& worker, double now, double expiry) {
  (void)now;
  Tx tx(*this);
  Stmt next(db_,
            "SELECT t.id, t.point_id, t.kind, t.seed, pt.ks, pt.kt, t.warm_start_result "
            "FROM task t JOIN point pt ON pt.id = t.point_id WHERE t.status = 'pending' "
            "ORDER BY t.id LIMIT 1");
  if (!next.step()) return std::nullopt;
  Lease l;
  l.task_id = next.integer(0);
  l.point_id = next.integer(1);
  l.kind = next.text(2) == "refine" ? TaskKind::kRefine : TaskKind::kOptimize;
  l.seed = static_cast<std::uint64_t>(next.integer(3));
  l.ks = next.real(4);
  l.kt = next.real(5);
  if (!next.isNull(6)) {
    Stmt warm(db_, "SELECT p, w FROM result WHERE id = ?1");
    if (warm.bind(1, next.integer(6)).step()) {
      l.warm_p = warm.doubles(0);
      l.warm_w = warm.doubles(1);
    }
  }
  if (next_lease_ == 0) {
    Stmt max_lease(db_, "SELECT COALESCE(MAX(lease_id), 0) + 1 FROM task");
    max_lease.step();
    next_lease_ = max_lease.integer(0);
  }
  l.lease_id = next_lease_++;
  Stmt update(db_,
              "UPDATE task SET status = 'leased', lease_id = ?1, lease_owner = ?2, "
              "lease_expiry = ?3 WHERE id = ?4");
  update.bind(1, l.lease_id).bind(2, worker).bind(3, expiry).bind(4, l.task_id).step();
  tx.commit();
  return l;
}

bool Store::renewLease(std::int64_t task_id, std::int64_t lease_id, double expiry) {
  Stmt s(db_,
         "UPDATE task SET lease_expiry = ?1 WHERE id = ?2 AND lease_id = ?3 AND status = 'leased'");
  s.bind(1, expiry).bind(2, task_id).bind(3, lease_id).step();
  return sqlite3_changes(db_) > 0;
}

int Store::expireLeases(double now, int max_attempts) {
  Tx tx(*this);
  std::vector<std::int64_t> failed_points;
  {
    Stmt failing(db_,
                 "SELECT point_id FROM task WHERE status = 'leased' AND lease_expiry < ?1 AND "
                 "attempts + 1 >= ?2");
    failing.bind(1, now).bind(2, max_attempts);
    while (failing.step()) failed_points.push_back(failing.integer(0));
  }
  Stmt s(db_,
         "UPDATE task SET attempts = attempts + 1, lease_owner = NULL, "
         "status = CASE WHEN attempts + 1 >= ?2 THEN 'failed' ELSE 'pending' END, "
         "failure_reason = CASE WHEN attempts + 1 >= ?2 THEN 'lease expired ' || (attempts + 1) "
         "|| ' time(s): worker lost or too slow' ELSE failure_reason END "
         "WHERE status = 'leased' AND lease_expiry < ?1");
  s.bind(1, now).bind(2, max_attempts).step();
  const int n = sqlite3_changes(db_);
  for (const std::int64_t p : failed_points) maybeQueueRefine(db_, p);
  tx.commit();
  return n;
}

Intake Store::recordResult(const ResultRecord& r, double now, const std::string& reject_reason) {
  Tx tx(*this);
  std::string reason = reject_reason;
  std::string status, kind;
  std::int64_t lease = -1, point = -1;
  {
    Stmt task(db_, "SELECT status, lease_id, kind, point_id FROM task WHERE id = ?1");
    if (task.bind(1, r.task_id).step()) {
      status = task.text(0);
      lease = task.isNull(1) ? -1 : task.integer(1);
      kind = task.text(2);
      point = task.integer(3);
    } else if (reason.empty()) {
      reason = "unknown task " + std::to_string(r.task_id);
    }
  }
  const bool counted = reason.empty() && status == "leased" && lease == r.lease_id;
  const bool converged = reason.empty() && r.solver_status == "success";
  Stmt insert(db_,
              "INSERT INTO result (task_id, lease_id, worker_id, solver_status, converged, cost, "
              "max_violation, max_violation_dense, iterations, seconds, p, w, synthetic, counted, "
              "rejected_reason, received_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, "
              "?11, ?12, ?13, ?14, ?15, ?16)");
  insert.bind(1, r.task_id).bind(2, r.lease_id).bind(3, r.worker_id).bind(4, r.solver_status)
      .bind(5, converged ? 1 : 0).bind(6, r.cost).bind(7, r.max_violation)
      .bind(8, r.max_violation_dense).bind(9, r.iterations).bind(10, r.seconds).bind(11, r.p)
      .bind(12, r.w).bind(13, r.synthetic ? 1 : 0).bind(14, counted ? 1 : 0);
  if (reason.empty()) insert.bindNull(15); else insert.bind(15, reason);
  insert.bind(16, now).step();
  const std::int64_t result_id = sqlite3_last_insert_rowid(db_);
  if (counted) {
    Stmt done(db_, "UPDATE task SET status = 'done', result_id = ?1, lease_owner = NULL WHERE id = ?2");
    done.bind(1, result_id).bind(2, r.task_id).step();
    Stmt worker(db_, "UPDATE worker SET tasks_done = tasks_done + 1 WHERE id = ?1");
    worker.bind(1, r.worker_id).step();
    if (kind == "optimize") maybeQueueRefine(db_, point);
  }
  tx.commit();
  if (!reason.empty()) return Intake::kRejected;
  return counted ? Intake::kCounted : Intake::kStale;
}

void Store::touchWorker(const std::string& id, const std::string& host, int pid,
                        const std::string& version, double now) {
  Stmt s(db_,
         "INSERT INTO worker (id, host, pid, version, first_seen, last_seen) VALUES "
         "(?1, ?2, ?3, ?4, ?5, ?5) ON CONFLICT(id) DO UPDATE SET last_seen = ?5, "
         "host = ?2, pid = ?3, version = ?4");
  s.bind(1, id).bind(2, host).bind(3, pid).bind(4, version).bind(5, now).step();
}

void Store::workerSeen(const std::string& id, double now) {
  Stmt s(db_, "UPDATE worker SET last_seen = ?2 WHERE id = ?1");
  s.bind(1, id).bind(2, now).step();
}

int Store::workersSeenSince(double since) const {
  Stmt s(db_, "SELECT COUNT(*) FROM worker WHERE last_seen >= ?1");
  s.bind(1, since).step();
  return static_cast<int>(s.integer(0));
}

Progress Store::progress() const {
  Progress p;
  {
    Stmt s(db_, "SELECT status, COUNT(*) FROM task GROUP BY status");
    while (s.step()) {
      const std::string status = s.text(0);
      const int n = static_cast<int>(s.integer(1));
      p.tasks_total += n;
      if (status == "pending") p.tasks_pending = n;
      if (status == "leased") p.tasks_leased = n;
      if (status == "done") p.tasks_done = n;
      if (status == "failed") p.tasks_failed = n;
    }
  }
  Stmt points(db_, "SELECT COUNT(*) FROM point");
  points.step();
  p.points_total = static_cast<int>(points.integer(0));
  Stmt results(db_, "SELECT COUNT(*), COALESCE(SUM(converged), 0) FROM result WHERE counted = 1");
  results.step();
  p.results_total = static_cast<int>(results.integer(0));
  p.results_converged = static_cast<int>(results.integer(1));
  Stmt workers(db_, "SELECT COUNT(*) FROM worker");
  workers.step();
  p.workers_total = static_cast<int>(workers.integer(0));
  return p;
}

int Store::resultsSince(double since) const {
  Stmt s(db_, "SELECT COUNT(*) FROM result WHERE counted = 1 AND received_at >= ?1");
  s.bind(1, since).step();
  return static_cast<int>(s.integer(0));
}

std::vector<BestRow> Store::bestPerPoint() const {
  std::vector<BestRow> rows;
  Stmt s(db_,
         "SELECT b.point_id, b.result_id, b.ks, b.kt, b.cost, b.max_violation, "
         "b.max_violation_dense, b.kind, r.p, r.w FROM best_per_point b JOIN result r ON "
         "r.id = b.result_id ORDER BY b.point_id");
  while (s.step()) {
    BestRow b;
    b.point_id = s.integer(0);
    b.result_id = s.integer(1);
    b.ks = s.real(2);
    b.kt = s.real(3);
    b.cost = s.real(4);
    b.max_violation = s.real(5);
    b.max_violation_dense = s.real(6);
    b.kind = s.text(7);
    b.p = s.doubles(8);
    b.w = s.doubles(9);
    rows.push_back(std::move(b));
  }
  return rows;
}

std::vector<CandidateRow> Store::convergedResults() const {
  std::vector<CandidateRow> rows;
  Stmt s(db_,
         "SELECT pt.id, r.id, pt.ks, pt.kt, t.kind, r.cost, r.max_violation_dense, r.p, r.w FROM result r "
         "JOIN task t ON t.id = r.task_id JOIN point pt ON pt.id = t.point_id "
         "WHERE r.counted = 1 AND r.converged = 1 ORDER BY pt.id, r.id");
  while (s.step()) {
    CandidateRow c;
    c.point_id = s.integer(0);
    c.result_id = s.integer(1);
    c.ks = s.real(2);
    c.kt = s.real(3);
    c.kind = s.text(4);
    c.cost = s.real(5);
    c.max_violation_dense = s.real(6);
    c.p = s.doubles(7);
    c.w = s.doubles(8);
    rows.push_back(std::move(c));
  }
  return rows;
}

void Store::replaceDataset(const std::vector<DatasetRow>& rows, double now) {
  Tx tx(*this);
  exec("DELETE FROM dataset");
  for (const DatasetRow& d : rows) {
    Stmt s(db_,
           "INSERT INTO dataset (point_id, result_id, kept, branch, reason, curated_at) VALUES "
           "(?1, ?2, ?3, ?4, ?5, ?6)");
    s.bind(1, d.point_id).bind(2, d.result_id).bind(3, d.kept ? 1 : 0).bind(4, d.branch).bind(5, d.reason).bind(6, now);
    s.step();
  }
  tx.commit();
}

std::vector<DatasetRow> Store::dataset() const {
  std::vector<DatasetRow> rows;
  Stmt s(db_,
         "SELECT d.point_id, d.result_id, d.kept, d.branch, d.reason, pt.ks, pt.kt, r.cost, r.p, r.w "
         "FROM dataset d JOIN point pt ON pt.id = d.point_id JOIN result r ON r.id = d.result_id "
         "ORDER BY d.point_id");
  while (s.step()) {
    DatasetRow d;
    d.point_id = s.integer(0);
    d.result_id = s.integer(1);
    d.kept = s.integer(2) != 0;
    d.branch = static_cast<int>(s.integer(3));
    d.reason = s.text(4);
    d.ks = s.real(5);
    d.kt = s.real(6);
    d.cost = s.real(7);
    d.p = s.doubles(8);
    d.w = s.doubles(9);
    rows.push_back(std::move(d));
  }
  return rows;
}

void Store::replaceEvaluations(const std::vector<EvaluationRow>& rows, double now) {
  Tx tx(*this);
  exec("DELETE FROM evaluation");
  for (const EvaluationRow& e : rows) {
    Stmt s(db_,
           "INSERT INTO evaluation (study, learner, spec, axis, density, train_samples, test_samples, mse, "
           "optimality_loss, max_violation, max_violation_dense, predict_seconds, selected, created_at) VALUES "
           "(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)");
    s.bind(1, e.study).bind(2, e.learner).bind(3, e.spec).bind(4, e.axis).bind(5, e.density);
    s.bind(6, e.train_samples).bind(7, e.test_samples);
    const auto real = [&](int i, double v) {
      if (std::isfinite(v)) s.bind(i, v);
      else s.bindNull(i);
    };
    real(8, e.mse);
    real(9, e.optimality_loss);
    real(10, e.max_violation);
    real(11, e.max_violation_dense);
    real(12, e.predict_seconds);
    s.bind(13, e.selected ? 1 : 0).bind(14, now).step();
  }
  tx.commit();
}

std::vector<EvaluationRow> Store::evaluations() const {
  std::vector<EvaluationRow> rows;
  Stmt s(db_,
         "SELECT study, learner, spec, axis, density, train_samples, test_samples, mse, optimality_loss, "
         "max_violation, max_violation_dense, predict_seconds, selected FROM evaluation ORDER BY id");
  const auto real = [&](int c) { return s.isNull(c) ? std::nan("") : s.real(c); };
  while (s.step()) {
    EvaluationRow e;
    e.study = s.text(0);
    e.learner = s.text(1);
    e.spec = s.text(2);
    e.axis = s.text(3);
    e.density = s.real(4);
    e.train_samples = static_cast<int>(s.integer(5));
    e.test_samples = static_cast<int>(s.integer(6));
    e.mse = real(7);
    e.optimality_loss = real(8);
    e.max_violation = real(9);
    e.max_violation_dense = real(10);
    e.predict_seconds = real(11);
    e.selected = s.integer(12) != 0;
    rows.push_back(std::move(e));
  }
  return rows;
}

std::int64_t Store::saveModel(const ModelRow& m, double now) {
  Tx tx(*this);
  Stmt s(db_,
         "INSERT INTO model (learner, spec, cv_mse, train_samples, bytes, created_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  s.bind(1, m.learner).bind(2, m.spec);
  if (std::isfinite(m.cv_mse)) s.bind(3, m.cv_mse);
  else s.bindNull(3);
  s.bind(4, m.train_samples);
  if (sqlite3_bind_blob(s.raw(), 5, m.bytes.data(), static_cast<int>(m.bytes.size()), SQLITE_TRANSIENT) != SQLITE_OK)
    throw std::runtime_error("store: cannot bind the model file");
  s.bind(6, now).step();
  const std::int64_t id = sqlite3_last_insert_rowid(db_);
  tx.commit();
  return id;
}

std::optional<ModelRow> Store::latestModel() const {
  Stmt s(db_, "SELECT id, learner, spec, cv_mse, train_samples, bytes FROM model ORDER BY id DESC LIMIT 1");
  if (!s.step()) return std::nullopt;
  ModelRow m;
  m.id = s.integer(0);
  m.learner = s.text(1);
  m.spec = s.text(2);
  m.cv_mse = s.isNull(3) ? std::nan("") : s.real(3);
  m.train_samples = static_cast<int>(s.integer(4));
  const int bytes = sqlite3_column_bytes(s.raw(), 5);
  const auto* blob = static_cast<const char*>(sqlite3_column_blob(s.raw(), 5));
  m.bytes.assign(blob ? blob : "", blob ? static_cast<std::size_t>(bytes) : 0);
  return m;
}

void Store::recordRobot(std::int64_t sweep_id, const std::string& urdf_text) {
  Stmt s(db_, "UPDATE sweep SET urdf_text = ?1 WHERE id = ?2 AND urdf_text IS NULL");
  s.bind(1, urdf_text).bind(2, sweep_id).step();
}

std::optional<SweepInfo> Store::sweep() const {
  Stmt s(db_,
         "SELECT id, config_text, config_hash, cost, solver, completed_at, urdf_text FROM sweep ORDER BY id LIMIT 1");
  if (!s.step()) return std::nullopt;
  SweepInfo i;
  i.id = s.integer(0);
  i.config_text = s.text(1);
  i.config_hash = s.text(2);
  i.cost = s.text(3);
  i.solver = s.text(4);
  i.completed = !s.isNull(5);
  i.urdf_text = s.text(6);
  return i;
}

bool Store::complete() const {
  // EXISTS stops at the first row: constant time however many tasks wait.
  Stmt s(db_,
         "SELECT EXISTS (SELECT 1 FROM task WHERE status = 'pending') OR "
         "EXISTS (SELECT 1 FROM task WHERE status = 'leased'), EXISTS (SELECT 1 FROM task)");
  s.step();
  return s.integer(1) != 0 && s.integer(0) == 0;
}

void Store::markComplete(std::int64_t sweep_id, double now) {
  Stmt s(db_, "UPDATE sweep SET completed_at = ?1 WHERE id = ?2");
  s.bind(1, now).bind(2, sweep_id).step();
}

}  // namespace gaitsweep::store
