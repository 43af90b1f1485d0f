#include "gaitsweep/store/store.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iterator>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <unordered_map>

#include <sqlite3.h>

namespace gaitsweep::store {
namespace {

constexpr const char* kSchemaHead = R"sql(
CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS sweep (
  id INTEGER PRIMARY KEY,
  config_text TEXT NOT NULL,
  config_hash TEXT NOT NULL,
  cost TEXT NOT NULL,
  solver TEXT NOT NULL,
  created_at REAL NOT NULL,
  completed_at REAL,
  urdf_text TEXT,
  urdf_hash TEXT
);
CREATE TABLE IF NOT EXISTS point (
  id INTEGER PRIMARY KEY,
  sweep_id INTEGER NOT NULL REFERENCES sweep(id),
  idx INTEGER NOT NULL,
  ks REAL NOT NULL,
  kt REAL NOT NULL,
  origin TEXT NOT NULL DEFAULT 'grid' CHECK (origin IN ('grid', 'adaptive')),
  round INTEGER NOT NULL DEFAULT 0,
  UNIQUE (sweep_id, idx)
);
)sql";

/// The task table (schema version 5: rollout tasks, whose point may be off the grid). The
/// migration from version 4 rebuilds it under another name.
constexpr const char* kTaskTable = R"sql(
CREATE TABLE IF NOT EXISTS task (
  id INTEGER PRIMARY KEY,
  point_id INTEGER REFERENCES point(id),
  kind TEXT NOT NULL CHECK (kind IN ('optimize', 'refine', 'rollout')),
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
  lease_seq INTEGER,
  UNIQUE (point_id, kind, start_index)
);
)sql";

constexpr const char* kSchemaTail = R"sql(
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
  received_at REAL NOT NULL,
  collocation BLOB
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
CREATE TABLE IF NOT EXISTS lapsed_lease (
  lease_id INTEGER PRIMARY KEY,
  task_id INTEGER NOT NULL,
  owner TEXT NOT NULL,
  lapsed_at REAL NOT NULL,
  result_id INTEGER
);
CREATE TABLE IF NOT EXISTS dropped_message (
  reason TEXT PRIMARY KEY,
  count INTEGER NOT NULL,
  first_at REAL NOT NULL,
  last_at REAL NOT NULL,
  last_peer TEXT
);
CREATE TABLE IF NOT EXISTS rollout_settings (
  hash TEXT PRIMARY KEY,
  toml TEXT NOT NULL,
  created_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS rollout_request (
  task_id INTEGER PRIMARY KEY,
  settings_hash TEXT NOT NULL,
  plan_key TEXT NOT NULL,
  ks REAL NOT NULL,
  kt REAL NOT NULL,
  point_id INTEGER,
  source TEXT NOT NULL CHECK (source IN ('optimal', 'predicted')),
  learner TEXT,
  spec TEXT,
  steps INTEGER NOT NULL,
  p BLOB NOT NULL,
  w BLOB NOT NULL,
  log INTEGER NOT NULL DEFAULT 0,
  UNIQUE (settings_hash, plan_key)
);
CREATE TABLE IF NOT EXISTS rollout (
  id INTEGER PRIMARY KEY,
  task_id INTEGER NOT NULL UNIQUE,
  ks REAL NOT NULL,
  kt REAL NOT NULL,
  point_id INTEGER,
  source TEXT NOT NULL,
  learner TEXT,
  spec TEXT,
  steps INTEGER NOT NULL,
  walked INTEGER NOT NULL,
  fell_at_s REAL,
  cause TEXT,
  max_base_x_error REAL,
  max_base_height_error REAL,
  max_pitch_error REAL,
  max_slip REAL,
  max_touchdown_error REAL,
  cop_rms REAL,
  cop_max REAL,
  max_torque_ratio REAL,
  saturated_fraction REAL,
  realtime_factor REAL,
  settings_hash TEXT NOT NULL,
  worker_id TEXT,
  seconds REAL,
  received_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS rollout_log (
  rollout_id INTEGER PRIMARY KEY REFERENCES rollout(id),
  dt_s REAL NOT NULL,
  sole_heel_x REAL NOT NULL,
  sole_toe_x REAL NOT NULL,
  columns TEXT NOT NULL,
  data BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS adaptive_round (
  round INTEGER PRIMARY KEY,
  sweep_id INTEGER NOT NULL REFERENCES sweep(id),
  planned_at REAL NOT NULL,
  criterion TEXT NOT NULL,
  learner TEXT NOT NULL,
  training_points INTEGER NOT NULL,
  held_out_points INTEGER NOT NULL,
  held_out_max_violation REAL,
  held_out_median_violation REAL,
  points INTEGER NOT NULL,
  stop_reason TEXT
);
CREATE VIEW IF NOT EXISTS rollout_summary AS
  SELECT source, learner, COUNT(*) AS rollouts, SUM(walked) AS walked, AVG(walked) AS success_rate,
         settings_hash
  FROM rollout GROUP BY settings_hash, source, learner;
)sql";


/// The best result per point: betterResult() in SQL (the slack written from its constant).
std::string bestPerPointView() {
  char slack[40];
  std::snprintf(slack, sizeof slack, "%.17g", kRefineSlack);
  return std::string(R"sql(
CREATE VIEW IF NOT EXISTS best_per_point AS
  SELECT pt.id AS point_id, pt.ks AS ks, pt.kt AS kt, r.cost AS cost,
         r.max_violation AS max_violation, r.max_violation_dense AS max_violation_dense,
         r.id AS result_id, t.kind AS kind
  FROM point pt
  JOIN result r ON r.id = (
    SELECT r2.id FROM result r2 JOIN task t2 ON t2.id = r2.task_id
    WHERE t2.point_id = pt.id AND r2.counted = 1 AND r2.converged = 1
    ORDER BY CASE WHEN t2.kind = 'refine' THEN r2.cost / (1.0 + )sql") +
         slack + R"sql() ELSE r2.cost END ASC,
             (t2.kind = 'refine') DESC, r2.id ASC LIMIT 1)
  JOIN task t ON t.id = r.task_id;
)sql";
}

/// Indexes on columns that a migration adds (created after it).
constexpr const char* kIndexes = R"sql(
CREATE INDEX IF NOT EXISTS task_by_owner ON task (lease_owner, lease_seq) WHERE status = 'leased';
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

/// The file a connection is on, for messages.
std::string fileOf(sqlite3* db) {
  const char* f = sqlite3_db_filename(db, "main");
  return f ? f : "?";
}

/// An error of SQLite on `db`, as a StoreError that names the file (and, for a full disk or
/// an I/O error, says so in words).
[[noreturn]] void fault(sqlite3* db, int rc, const std::string& context = "") {
  std::string what = sqlite3_errmsg(db);
  const int primary = rc & 0xff;
  if (primary == SQLITE_FULL) what = "the disk is full (" + what + ")";
  if (primary == SQLITE_IOERR) what = "I/O error (" + what + ")";
  if (primary == SQLITE_READONLY) what = "the file is read-only (" + what + ")";
  throw StoreError("database '" + fileOf(db) + "': " + what + (context.empty() ? "" : " in: " + context));
}

/// A prepared statement with positional binds; reset (not finalized) on destruction.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    sqlite3_stmt*& cached = cacheOf(db).statements[sql];
    if (!cached) {
      const int rc = sqlite3_prepare_v2(db, sql, -1, &cached, nullptr);
      if (rc != SQLITE_OK) {
        cached = nullptr;
        fault(db, rc, sql);
      }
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
  Stmt& bind(int i, std::uint64_t v) { return bind(i, static_cast<std::int64_t>(v)); }  // bit pattern kept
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
  /// A blob even when v is empty (bind() of an empty vector binds NULL).
  Stmt& bindBlob(int i, const std::vector<double>& v) {
    return v.empty() ? check(sqlite3_bind_zeroblob(stmt_, i, 0)) : bind(i, v);
  }
  /// True while there is a row.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fault(db_, sqlite3_extended_errcode(db_), sqlite3_sql(stmt_));
  }
  double real(int c) const { return sqlite3_column_double(stmt_, c); }
  std::int64_t integer(int c) const { return sqlite3_column_int64(stmt_, c); }
  std::uint64_t unsigned64(int c) const { return static_cast<std::uint64_t>(sqlite3_column_int64(stmt_, c)); }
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
    if (rc != SQLITE_OK) fault(db_, rc);
    return *this;
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

/// RAII transaction that joins an enclosing begin()/commit() batch: leaving its scope
/// normally commits; leaving it by an exception rolls the whole transaction back, the
/// enclosing batch included (Optuna's scoped session: commit on success, roll back on any
/// exception, re-raise).
class Tx {
 public:
  explicit Tx(Store& s) : s_(s), exceptions_(std::uncaught_exceptions()) { s_.begin(); }
  ~Tx() noexcept(false) {
    if (done_) return;
    if (std::uncaught_exceptions() > exceptions_) s_.rollback();
    else s_.commit();
  }
  Tx(const Tx&) = delete;
  Tx& operator=(const Tx&) = delete;
  void commit() {
    done_ = true;
    s_.commit();
  }

 private:
  Store& s_;
  int exceptions_;
  bool done_ = false;
};

void maybeQueueRefine(sqlite3* db, std::int64_t point_id) {
  Stmt open(db,
            "SELECT COUNT(*) FROM task WHERE point_id = ?1 AND kind = 'optimize' "
            "AND status NOT IN ('done', 'failed')");
  open.bind(1, point_id).step();
  if (open.integer(0) > 0) return;
  // The cheapest converged start; without one, the start that came closest to the dense
  // bound after Ipopt converged (dense_infeasible): its refine gets more rounds of adaptive
  // collocation on the start's collocation.
  Stmt best(db,
            "SELECT r.id FROM result r JOIN task t ON t.id = r.task_id WHERE t.point_id = ?1 "
            "AND t.kind = 'optimize' AND r.counted = 1 AND (r.converged = 1 OR r.solver_status = "
            "'dense_infeasible') ORDER BY r.converged DESC, CASE WHEN r.converged = 1 THEN r.cost "
            "ELSE r.max_violation_dense END ASC, r.id ASC LIMIT 1");
  if (!best.bind(1, point_id).step()) return;  // no converged start: nothing to refine
  Stmt insert(db,
              "INSERT OR IGNORE INTO task (point_id, kind, start_index, seed, status, "
              "warm_start_result) VALUES (?1, 'refine', 0, 0, 'pending', ?2)");
  insert.bind(1, point_id).bind(2, best.integer(0)).step();
}

/// Text from the network, cut to a length that a row may hold.
/// At most n bytes of s (and "..." when cut), cut where no UTF-8 character is split: the text
/// may come from a peer, and a split character makes it invalid UTF-8 (JSON output refuses it).
std::string bounded(const std::string& s, std::size_t n = 200) {
  if (s.size() <= n) return s;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;  // s[n] continues a character
  return s.substr(0, n) + "...";
}

/// The holder of a writer lock, as written into the lock file.
std::string holderText() {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  return "host " + std::string(host) + ", pid " + std::to_string(getpid());
}

}  // namespace

double now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

const char* taskKindName(TaskKind kind) {
  switch (kind) {
    case TaskKind::kOptimize: return "optimize";
    case TaskKind::kRefine: return "refine";
    case TaskKind::kRollout: return "rollout";
  }
  return "?";
}

bool betterResult(double cost_a, bool refine_a, std::int64_t id_a, double cost_b, bool refine_b, std::int64_t id_b) {
  const double a = refine_a ? cost_a / (1.0 + kRefineSlack) : cost_a;
  const double b = refine_b ? cost_b / (1.0 + kRefineSlack) : cost_b;
  if (a != b) return a < b;
  if (refine_a != refine_b) return refine_a;
  return id_a < id_b;
}

const char* intakeName(Intake intake) {
  switch (intake) {
    case Intake::kCounted: return "counted";
    case Intake::kStale: return "stale";
    case Intake::kRejected: return "rejected";
    case Intake::kDropped: return "dropped";
  }
  return "?";
}

Store::Store(const std::string& path, Access access) : path_(path), access_(access) {
  if (access == Access::kRead) openForReading();
  else openForWriting();
}

namespace {

/// What the path holds before any open: nothing, an empty file, or something else.
enum class Existing { kNone, kEmpty, kFile };

Existing inspect(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return Existing::kNone;
    throw std::invalid_argument("database '" + path + "': " + std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) throw std::invalid_argument("database '" + path + "' is a directory");
  if (!S_ISREG(st.st_mode)) throw std::invalid_argument("database '" + path + "' is not a regular file");
  return st.st_size == 0 ? Existing::kEmpty : Existing::kFile;
}

/// Checks, without writing, that an open connection is on a gaitsweep database; returns its
/// schema version (0 for a SQLite file with no table at all).
int gaitsweepVersion(sqlite3* db, const std::string& path) {
  sqlite3_stmt* s = nullptr;
  const auto one = [&](const char* sql) -> std::optional<std::int64_t> {
    if (sqlite3_prepare_v2(db, sql, -1, &s, nullptr) != SQLITE_OK) {
      const std::string why = sqlite3_errmsg(db);
      sqlite3_finalize(s);
      if (sqlite3_errcode(db) == SQLITE_NOTADB)
        throw std::invalid_argument("database '" + path + "' is not a SQLite database");
      throw std::invalid_argument("database '" + path + "': " + why);
    }
    const int rc = sqlite3_step(s);
    std::optional<std::int64_t> v;
    if (rc == SQLITE_ROW) v = sqlite3_column_int64(s, 0);
    const int err = sqlite3_errcode(db);
    sqlite3_finalize(s);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
      if (err == SQLITE_NOTADB) throw std::invalid_argument("database '" + path + "' is not a SQLite database");
      throw std::invalid_argument("database '" + path + "': " + sqlite3_errstr(err));
    }
    return v;
  };
  const auto tables = one("SELECT COUNT(*) FROM sqlite_master WHERE type = 'table'");
  if (!tables || *tables == 0) return 0;
  const auto has_version =
      one("SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = 'schema_version'");
  if (!has_version || *has_version == 0)
    throw std::invalid_argument("database '" + path + "' is not a gaitsweep database (no schema_version table)");
  const auto version = one("SELECT version FROM schema_version");
  if (!version) throw std::invalid_argument("database '" + path + "' has an empty schema_version table");
  return static_cast<int>(*version);
}

/// Opens an existing file for reading only, in a way that still works on a WAL database a
/// killed writer left behind (SQLITE_OPEN_READONLY cannot rebuild its WAL index and reports
/// "database is locked"): read-write without create, query_only, and no checkpoint at close,
/// so that nothing of ours ever reaches the file. A file the OS protects opens read-only.
sqlite3* openWithoutWriting(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    const std::string why = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw std::invalid_argument("database '" + path + "': cannot open: " + why);
  }
  sqlite3_busy_timeout(db, 5000);
  sqlite3_db_config(db, SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 1, nullptr);
  sqlite3_exec(db, "PRAGMA query_only = 1", nullptr, nullptr, nullptr);
  return db;
}

}  // namespace

void Store::openForReading() {
  switch (inspect(path_)) {
    case Existing::kNone:
      throw std::invalid_argument("database '" + path_ + "' does not exist");
    case Existing::kEmpty:
      throw std::invalid_argument("database '" + path_ + "' is an empty file, not a gaitsweep database");
    case Existing::kFile:
      break;
  }
  db_ = openWithoutWriting(path_);
  try {
    const int version = gaitsweepVersion(db_, path_);
    if (version == 0) throw std::invalid_argument("database '" + path_ + "' holds no gaitsweep tables");
    if (version != kSchemaVersion)
      throw std::invalid_argument(
          "database '" + path_ + "' has schema version " + std::to_string(version) + "; this build reads " +
          std::to_string(kSchemaVersion) +
          (version < kSchemaVersion ? " (a writing command such as `gaitsweep coordinator` or `curate` migrates it)"
                                    : ""));
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

void Store::openForWriting() {
  const Existing existing = inspect(path_);
  if (existing == Existing::kEmpty)
    throw std::invalid_argument("database '" + path_ +
                                "' is an empty file, not a gaitsweep database; remove it or choose a new path");
  if (existing == Existing::kFile) {  // refuse a foreign file before anything writes to it
    sqlite3* probe = openWithoutWriting(path_);
    try {
      const int version = gaitsweepVersion(probe, path_);
      if (version > kSchemaVersion)
        throw std::invalid_argument("database '" + path_ + "' has schema version " + std::to_string(version) +
                                    "; this build reads " + std::to_string(kSchemaVersion));
    } catch (...) {
      sqlite3_close(probe);
      throw;
    }
    sqlite3_close(probe);
  }
  // One writer: an exclusive flock on <db>.lock, released by the kernel when the holder dies.
  const std::string lock_path = path_ + ".lock";
  lock_fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (lock_fd_ < 0)
    throw std::invalid_argument("database '" + path_ + "': cannot open its lock file '" + lock_path +
                                "': " + std::strerror(errno));
  if (flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    char buf[512] = {0};
    const ssize_t n = pread(lock_fd_, buf, sizeof buf - 1, 0);
    std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "unknown";
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw std::invalid_argument("database '" + path_ + "' is in use by another writer (" + holder +
                                "; lock file '" + lock_path + "'): one writer per database");
  }
  const std::string me = holderText() + "\n";
  if (ftruncate(lock_fd_, 0) != 0 || pwrite(lock_fd_, me.data(), me.size(), 0) < 0) {
    // The lock holds regardless; only its description is missing.
  }
  const int flags = SQLITE_OPEN_READWRITE | (existing == Existing::kNone ? SQLITE_OPEN_CREATE : 0);
  if (sqlite3_open_v2(path_.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw std::invalid_argument("database '" + path_ + "': cannot open: " + why);
  }
  sqlite3_busy_timeout(db_, 5000);
  try {
    exec("PRAGMA journal_mode = WAL");
    exec("PRAGMA synchronous = NORMAL");  // WAL: durable against a killed process
    // Checkpoints (the only fsyncs with synchronous = NORMAL) every ~40 MB of log, not 4 MB.
    exec("PRAGMA wal_autocheckpoint = 10000");
    exec("PRAGMA cache_size = -65536");
    exec("PRAGMA foreign_keys = ON");
    exec("BEGIN IMMEDIATE");
    exec(kSchemaHead);
    exec(kTaskTable);
    exec(kSchemaTail);
    exec(bestPerPointView().c_str());
    int found = 0;  // read, and the statement reset, before a migration drops tables
    {
      Stmt version(db_, "SELECT version FROM schema_version");
      if (version.step()) found = static_cast<int>(version.integer(0));
    }
    if (found == 0) {
      exec(("INSERT INTO schema_version (version) VALUES (" + std::to_string(kSchemaVersion) + ")").c_str());
    } else if (found != kSchemaVersion) {
      migrate(found);
    }
    exec(kIndexes);
    exec("COMMIT");
  } catch (const std::exception& e) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    dropCache(db_);
    sqlite3_close(db_);
    db_ = nullptr;
    ::close(lock_fd_);
    lock_fd_ = -1;
    const std::string what = e.what();
    if (what.rfind("database '", 0) == 0) throw std::invalid_argument(what);
    throw std::invalid_argument("database '" + path_ + "': " + what);
  }
}

void Store::migrate(int from) {
  // Each step only adds: tables and views come from kSchema (IF NOT EXISTS), columns here.
  if (from < 1 || from > kSchemaVersion)
    throw std::invalid_argument("database '" + path_ + "' has schema version " + std::to_string(from) +
                                "; this build reads " + std::to_string(kSchemaVersion));
  if (from < 2) exec("ALTER TABLE sweep ADD COLUMN urdf_text TEXT");
  if (from < 3) {
    // best_per_point follows betterResult() (before: refined first, whatever its cost).
    exec("DROP VIEW best_per_point");
    exec(bestPerPointView().c_str());
    exec("ALTER TABLE sweep ADD COLUMN urdf_hash TEXT");
    exec("ALTER TABLE task ADD COLUMN lease_seq INTEGER");
    exec("UPDATE task SET lease_seq = id WHERE status = 'leased'");
  }
  // The collocation a result was solved on; NULL: solved before adaptive collocation existed.
  if (from < 4) exec("ALTER TABLE result ADD COLUMN collocation BLOB");
  if (from < 5) {
    // Rollout tasks: task.kind may be 'rollout' and task.point_id NULL (a point off the grid).
    // SQLite changes neither a CHECK nor a NOT NULL in place: the table is rebuilt (views
    // that name it are dropped first and made again).
    for (const char* view : {"progress", "best_per_point", "training_set"})
      exec(("DROP VIEW IF EXISTS " + std::string(view)).c_str());
    std::string rebuilt = kTaskTable;
    rebuilt.replace(rebuilt.find("IF NOT EXISTS task ("), 20, "task_v5 (");
    exec(rebuilt.c_str());
    exec("INSERT INTO task_v5 (id, point_id, kind, start_index, seed, status, attempts, lease_id, lease_owner, "
         "lease_expiry, warm_start_result, result_id, failure_reason, lease_seq) SELECT id, point_id, kind, "
         "start_index, seed, status, attempts, lease_id, lease_owner, lease_expiry, warm_start_result, result_id, "
         "failure_reason, lease_seq FROM task");
    exec("DROP TABLE task");
    exec("ALTER TABLE task_v5 RENAME TO task");
    exec(kSchemaTail);
    exec(bestPerPointView().c_str());
  }
  // The validation's ZMP-tracking logs: rollout_request.log (rollout_log comes from the schema).
  // (Before version 5 the table did not exist: the schema above made it with the column.)
  if (from < 6) {
    bool has_log = false;
    {
      Stmt q(db_, "SELECT COUNT(*) FROM pragma_table_info('rollout_request') WHERE name = 'log'");
      has_log = q.step() && q.integer(0) > 0;
    }
    if (!has_log) exec("ALTER TABLE rollout_request ADD COLUMN log INTEGER NOT NULL DEFAULT 0");
  }
  // Adaptive sampling: where a point came from (adaptive_round comes from the schema).
  // (Tests rebuild older schemas from this one: a column may be there already.)
  if (from < 7) {
    bool has_origin = false;
    {
      Stmt q(db_, "SELECT COUNT(*) FROM pragma_table_info('point') WHERE name = 'origin'");
      has_origin = q.step() && q.integer(0) > 0;
    }
    if (!has_origin) {
      exec("ALTER TABLE point ADD COLUMN origin TEXT NOT NULL DEFAULT 'grid' CHECK (origin IN ('grid', 'adaptive'))");
      exec("ALTER TABLE point ADD COLUMN round INTEGER NOT NULL DEFAULT 0");
    }
  }
  exec(("UPDATE schema_version SET version = " + std::to_string(kSchemaVersion)).c_str());
}

Store::~Store() {
  if (db_) {
    if (depth_ > 0) rollback();
    dropCache(db_);  // finalizes the cached statements
    sqlite3_close(db_);
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the writer lock
}

void Store::exec(const char* sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    sqlite3_free(err);
    fault(db_, sqlite3_extended_errcode(db_), std::string(sql).substr(0, 60));
  }
}

void Store::begin() {
  if (access_ == Access::kRead) throw std::logic_error("store: a write on a read-only database");
  if (depth_ == 0) {
    exec("BEGIN IMMEDIATE");
    aborted_ = false;
  } else if (aborted_) {
    throw StoreError("database '" + path_ + "': a write inside a batch that was already rolled back");
  }
  ++depth_;
}

void Store::commit() {
  if (depth_ == 0) throw std::logic_error("store: commit() without begin()");
  if (aborted_) {
    if (--depth_ == 0) aborted_ = false;
    throw StoreError("database '" + path_ + "': the batch was rolled back after an error; nothing of it is stored");
  }
  if (--depth_ > 0) return;
  const int rc = sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) {
    try {
      fault(db_, sqlite3_extended_errcode(db_), "COMMIT");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);  // after the message is taken
      throw;
    }
  }
}

void Store::rollback() noexcept {
  if (depth_ == 0) return;
  if (!aborted_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  aborted_ = true;
  if (--depth_ == 0) aborted_ = false;
}

int Store::schemaVersion() const {
  Stmt s(db_, "SELECT version FROM schema_version");
  return s.step() ? static_cast<int>(s.integer(0)) : 0;
}

void Store::checkFile() const {
  int moved = 0;
  if (sqlite3_file_control(db_, "main", SQLITE_FCNTL_HAS_MOVED, &moved) != SQLITE_OK) moved = 0;
  struct stat st {};
  if (moved || stat(path_.c_str(), &st) != 0)
    throw StoreError("database '" + path_ +
                     "' was deleted or moved while in use; stopping (the results it held went with it)");
}

std::int64_t Store::openSweep(const SweepIdentity& id, double now) {
  Tx tx(*this);
  Stmt find(db_, "SELECT id, config_hash, urdf_text, urdf_hash FROM sweep ORDER BY id LIMIT 1");
  if (find.step()) {
    const std::int64_t sweep_id = find.integer(0);
    if (find.text(1) != id.config_hash)
      throw std::invalid_argument("database '" + path_ + "' holds a sweep of config hash " + find.text(1) +
                                  ", not " + id.config_hash + "; use a new database for a changed config");
    const std::string old_urdf = find.text(2), old_hash = find.text(3);
    if (!find.isNull(2) && old_urdf != id.urdf_text)
      throw std::invalid_argument("database '" + path_ + "' holds a sweep of another robot (URDF hash " +
                                  (old_hash.empty() ? std::string("unrecorded") : old_hash) + ", not " + id.urdf_hash +
                                  "); use a new database for a changed URDF");
    // The same identity, but perhaps other tables outside it ([rollout], [validation],
    // [sweep.adaptive]): the sweep records the config it was last served with.
    Stmt text(db_, "UPDATE sweep SET config_text = ?1 WHERE id = ?2 AND config_text != ?1");
    text.bind(1, id.config_text).bind(2, sweep_id).step();
    if (find.isNull(2) || old_hash.empty()) {  // recorded once (older schemas kept neither or only the text)
      Stmt robot(db_, "UPDATE sweep SET urdf_text = ?1, urdf_hash = ?2 WHERE id = ?3");
      robot.bind(1, id.urdf_text).bind(2, id.urdf_hash).bind(3, sweep_id).step();
    }
    tx.commit();
    return sweep_id;
  }
  Stmt insert(db_,
              "INSERT INTO sweep (config_text, config_hash, cost, solver, created_at, urdf_text, urdf_hash) "
              "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  insert.bind(1, id.config_text).bind(2, id.config_hash).bind(3, id.cost).bind(4, id.solver).bind(5, now);
  insert.bind(6, id.urdf_text).bind(7, id.urdf_hash).step();
  const std::int64_t sweep_id = sqlite3_last_insert_rowid(db_);
  tx.commit();
  return sweep_id;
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
    // A resumed sweep whose starts had all finished without their refine being queued (a
    // database from before the dense_infeasible fallback) gets it now.
    maybeQueueRefine(db_, pid);
  }
  tx.commit();
}

std::optional<Lease> Store::leaseNext(const std::string& owner, double now, double expiry,
                                     std::uint64_t lease_id) {
  (void)now;
  if (lease_id == 0) throw std::logic_error("store: lease id 0");
  Tx tx(*this);
  Stmt next(db_,
            "SELECT t.id, t.kind, t.seed, COALESCE(rr.ks, pt.ks), COALESCE(rr.kt, pt.kt), t.warm_start_result, "
            "rr.steps, rr.p, rr.w, rs.toml, COALESCE(rr.log, 0) FROM task t LEFT JOIN point pt ON pt.id = t.point_id "
            "LEFT JOIN rollout_request rr ON rr.task_id = t.id LEFT JOIN rollout_settings rs ON rs.hash = "
            "rr.settings_hash WHERE t.status = 'pending' ORDER BY t.id LIMIT 1");
  if (!next.step()) {
    tx.commit();
    return std::nullopt;
  }
  Lease l;
  l.task_id = next.integer(0);
  const std::string kind = next.text(1);
  l.kind = kind == "refine" ? TaskKind::kRefine : kind == "rollout" ? TaskKind::kRollout : TaskKind::kOptimize;
  l.seed = static_cast<std::uint64_t>(next.integer(2));
  l.ks = next.real(3);
  l.kt = next.real(4);
  if (!next.isNull(5)) {
    Stmt warm(db_, "SELECT p, w, collocation FROM result WHERE id = ?1");
    if (warm.bind(1, next.integer(5)).step()) {
      l.warm_p = warm.doubles(0);
      l.warm_w = warm.doubles(1);
      l.warm_collocation = warm.doubles(2);
    }
  }
  if (l.kind == TaskKind::kRollout) {
    l.steps = static_cast<int>(next.integer(6));
    l.gait_p = next.doubles(7);
    l.gait_w = next.doubles(8);
    l.settings_toml = next.text(9);
    l.want_log = next.integer(10) != 0;
  }
  if (next_seq_ == 0) {
    Stmt max_seq(db_, "SELECT COALESCE(MAX(lease_seq), 0) + 1 FROM task");
    max_seq.step();
    next_seq_ = max_seq.integer(0);
  }
  l.lease_id = lease_id;
  Stmt update(db_,
              "UPDATE task SET status = 'leased', lease_id = ?1, lease_owner = ?2, lease_expiry = ?3, "
              "lease_seq = ?4 WHERE id = ?5");
  update.bind(1, l.lease_id).bind(2, owner).bind(3, expiry).bind(4, next_seq_++).bind(5, l.task_id).step();
  tx.commit();
  return l;
}

std::vector<std::uint64_t> Store::renewLeases(const std::string& owner, const std::vector<std::uint64_t>& lease_ids,
                                              double expiry) {
  Tx tx(*this);
  std::vector<std::uint64_t> lost;
  for (const std::uint64_t id : lease_ids) {
    Stmt s(db_,
           "UPDATE task SET lease_expiry = MAX(lease_expiry, ?1) WHERE lease_id = ?2 AND lease_owner = ?3 "
           "AND status = 'leased'");
    s.bind(1, expiry).bind(2, id).bind(3, owner).step();
    if (sqlite3_changes(db_) == 0) lost.push_back(id);
  }
  tx.commit();
  return lost;
}

void Store::extendLeases(double expiry) {
  Tx tx(*this);
  Stmt s(db_, "UPDATE task SET lease_expiry = ?1 WHERE status = 'leased' AND lease_expiry < ?1");
  s.bind(1, expiry).step();
  tx.commit();
}

std::vector<Lapsed> Store::expireLeases(double now, int max_attempts) {
  Tx tx(*this);
  struct Row {
    std::int64_t task, point;
    std::uint64_t lease;
    std::string owner;
    int attempts;
    bool charged;
  };
  std::vector<Row> rows;
  {
    // Charged: no other current lease of the same owner is older (the owner's worker runs
    // its leases in the order they were issued, so only its oldest one was running).
    Stmt lapsed(db_,
                "SELECT t.id, t.point_id, t.lease_id, t.lease_owner, t.attempts, NOT EXISTS (SELECT 1 FROM task o "
                "WHERE o.status = 'leased' AND o.lease_owner = t.lease_owner AND o.lease_seq < t.lease_seq) "
                "FROM task t WHERE t.status = 'leased' AND t.lease_expiry < ?1");
    lapsed.bind(1, now);
    while (lapsed.step())
      rows.push_back({lapsed.integer(0), lapsed.integer(1), lapsed.unsigned64(2), lapsed.text(3),
                      static_cast<int>(lapsed.integer(4)), lapsed.integer(5) != 0});
  }
  std::vector<Lapsed> out;
  for (const Row& r : rows) {
    const int attempts = r.attempts + (r.charged ? 1 : 0);
    const bool failed = r.charged && attempts >= max_attempts;
    Stmt update(db_,
                "UPDATE task SET attempts = ?1, lease_owner = NULL, lease_expiry = NULL, status = ?2, "
                "failure_reason = ?3 WHERE id = ?4");
    update.bind(1, attempts).bind(2, std::string(failed ? "failed" : "pending"));
    if (failed)
      update.bind(3, "lease lapsed " + std::to_string(attempts) + " time(s) while running: worker lost, killed or too slow");
    else
      update.bindNull(3);
    update.bind(4, r.task).step();
    Stmt record(db_,
                "INSERT OR REPLACE INTO lapsed_lease (lease_id, task_id, owner, lapsed_at) VALUES (?1, ?2, ?3, ?4)");
    record.bind(1, r.lease).bind(2, r.task).bind(3, r.owner).bind(4, now).step();
    if (failed) maybeQueueRefine(db_, r.point);
    out.push_back({r.task, r.owner, r.charged, failed});
  }
  tx.commit();
  return out;
}

std::vector<std::pair<std::string, int>> Store::leasesByOwner() const {
  std::vector<std::pair<std::string, int>> out;
  Stmt s(db_, "SELECT lease_owner, COUNT(*) FROM task WHERE status = 'leased' GROUP BY lease_owner");
  while (s.step()) out.emplace_back(s.text(0), static_cast<int>(s.integer(1)));
  return out;
}

namespace {

/// The task a result names, as result intake needs it.
struct TaskState {
  bool known = false;
  std::string status, kind, owner;
  std::uint64_t lease = 0;
  std::int64_t point = -1;
  int attempts = 0;
};

TaskState taskState(sqlite3* db, std::int64_t task_id) {
  TaskState t;
  Stmt task(db, "SELECT status, lease_id, kind, point_id, lease_owner, attempts FROM task WHERE id = ?1");
  if (!task.bind(1, task_id).step()) return t;
  t.known = true;
  t.status = task.text(0);
  t.lease = task.isNull(1) ? 0 : task.unsigned64(1);
  t.kind = task.text(2);
  t.point = task.integer(3);
  t.owner = task.text(4);
  t.attempts = static_cast<int>(task.integer(5));
  return t;
}

/// Stores a result row (a rejected one without its payload); returns its id.
std::int64_t insertResult(sqlite3* db, const ResultRecord& r, bool counted, const std::string& reject_reason,
                          double now) {
  const bool valid = reject_reason.empty();
  Stmt insert(db,
              "INSERT INTO result (task_id, lease_id, worker_id, solver_status, converged, cost, "
              "max_violation, max_violation_dense, iterations, seconds, p, w, synthetic, counted, "
              "rejected_reason, received_at, collocation) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, "
              "?11, ?12, ?13, ?14, ?15, ?16, ?17)");
  insert.bind(1, r.task_id).bind(2, r.lease_id).bind(3, bounded(r.worker_id)).bind(4, bounded(r.solver_status, 64))
      .bind(5, valid && r.solver_status == kConvergedStatus ? 1 : 0);
  const auto real = [&](int i, double v) {
    if (std::isfinite(v)) insert.bind(i, v);
    else insert.bindNull(i);
  };
  real(6, r.cost);
  real(7, r.max_violation);
  real(8, r.max_violation_dense);
  insert.bind(9, r.iterations);
  real(10, r.seconds);
  if (valid) insert.bind(11, r.p).bind(12, r.w);
  else insert.bindNull(11).bindNull(12);
  insert.bind(13, r.synthetic ? 1 : 0).bind(14, counted ? 1 : 0);
  if (valid) insert.bindNull(15);
  else insert.bind(15, bounded(reject_reason));
  insert.bind(16, now);
  if (valid) insert.bindBlob(17, r.collocation);  // an empty one is X'', not NULL
  else insert.bindNull(17);
  insert.step();
  return sqlite3_last_insert_rowid(db);
}

/// A rejected result ends its lease and costs an attempt (failed at max_attempts); true when
/// the task failed for good.
bool endRejectedLease(sqlite3* db, std::int64_t task_id, int attempts, int max_attempts, const std::string& why) {
  const bool failed = attempts + 1 >= max_attempts;
  Stmt end(db,
           "UPDATE task SET attempts = attempts + 1, lease_owner = NULL, lease_expiry = NULL, "
           "status = ?1, failure_reason = ?2 WHERE id = ?3");
  end.bind(1, std::string(failed ? "failed" : "pending")).bind(2, "rejected result: " + bounded(why)).bind(3, task_id).step();
  return failed;
}

/// The rollout table's metric columns, in the order the INSERT and the SELECT name them
/// (max_base_x_error ... realtime_factor): one list for both.
constexpr double RolloutRecord::*kRolloutMetrics[] = {
    &RolloutRecord::max_base_x_error,    &RolloutRecord::max_base_height_error, &RolloutRecord::max_pitch_error,
    &RolloutRecord::max_slip,            &RolloutRecord::max_touchdown_error,   &RolloutRecord::cop_rms,
    &RolloutRecord::cop_max,             &RolloutRecord::max_torque_ratio,      &RolloutRecord::saturated_fraction,
    &RolloutRecord::realtime_factor};
constexpr int kNumRolloutMetrics = static_cast<int>(std::size(kRolloutMetrics));

}  // namespace

IntakeOutcome Store::recordRollout(const ResultRecord& r, int attempts, bool holder, const std::string& reject_reason,
                                   double now, int max_attempts) {
  if (!holder) return {Intake::kStale, "lapsed lease (a rollout is stored once, by its lease holder)"};
  std::string why = reject_reason;
  if (why.empty() && !r.rollout) why = "a rollout task's result without a rollout outcome";
  if (!why.empty()) {
    endRejectedLease(db_, r.task_id, attempts, max_attempts, why);
    return {Intake::kRejected, why};
  }
  const RolloutRecord& o = *r.rollout;
  Stmt insert(db_,
              "INSERT INTO rollout (task_id, ks, kt, point_id, source, learner, spec, steps, walked, fell_at_s, "
              "cause, max_base_x_error, max_base_height_error, max_pitch_error, max_slip, max_touchdown_error, "
              "cop_rms, cop_max, max_torque_ratio, saturated_fraction, realtime_factor, settings_hash, worker_id, "
              "seconds, received_at) SELECT ?1, rr.ks, rr.kt, rr.point_id, rr.source, rr.learner, rr.spec, rr.steps, "
              "?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, rr.settings_hash, ?15, ?16, ?17 "
              "FROM rollout_request rr WHERE rr.task_id = ?1");
  insert.bind(1, r.task_id).bind(2, o.walked ? 1 : 0);
  if (o.fell_at_s && std::isfinite(*o.fell_at_s)) insert.bind(3, *o.fell_at_s);
  else insert.bindNull(3);
  if (o.cause.empty()) insert.bindNull(4);
  else insert.bind(4, bounded(o.cause, 32));
  for (int i = 0; i < kNumRolloutMetrics; ++i) {
    const double v = o.*kRolloutMetrics[i];
    if (std::isfinite(v)) insert.bind(5 + i, v);
    else insert.bindNull(5 + i);
  }
  insert.bind(15, bounded(r.worker_id));
  if (std::isfinite(r.seconds)) insert.bind(16, r.seconds);
  else insert.bindNull(16);
  insert.bind(17, now);
  insert.step();
  if (!o.log.empty()) {  // kept only where the request asked for it
    const std::int64_t rollout_id = sqlite3_last_insert_rowid(db_);
    Stmt wanted(db_, "SELECT log FROM rollout_request WHERE task_id = ?1");
    if (wanted.bind(1, r.task_id).step() && wanted.integer(0) != 0) {
      Stmt log(db_,
               "INSERT INTO rollout_log (rollout_id, dt_s, sole_heel_x, sole_toe_x, columns, data) "
               "VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
      log.bind(1, rollout_id).bind(2, o.log_dt_s).bind(3, o.sole_heel_x).bind(4, o.sole_toe_x);
      log.bind(5, std::string(kRolloutLogColumns)).bind(6, o.log).step();
    }
  }
  Stmt done(db_, "UPDATE task SET status = 'done', lease_owner = NULL WHERE id = ?1");
  done.bind(1, r.task_id).step();
  Stmt worker(db_, "UPDATE worker SET tasks_done = tasks_done + 1 WHERE id = ?1");
  worker.bind(1, r.worker_id).step();
  return {Intake::kCounted, ""};
}

IntakeOutcome Store::recordResult(const ResultRecord& r, double now, const std::string& reject_reason,
                                  int max_attempts) {
  Tx tx(*this);
  const TaskState t = taskState(db_, r.task_id);
  std::string reason = reject_reason;
  if (reason.empty() && t.known && t.kind != "rollout" && r.rollout) reason = "a rollout outcome for a solve task";
  const bool holder = t.known && t.status == "leased" && r.lease_id != 0 && t.lease == r.lease_id && t.owner == r.worker_id;
  bool lapsed = false;  // the sender held this lease once, and it lapsed without a late result yet
  if (!holder && t.known && r.lease_id != 0) {
    Stmt q(db_, "SELECT 1 FROM lapsed_lease WHERE lease_id = ?1 AND task_id = ?2 AND owner = ?3 AND result_id IS NULL");
    lapsed = q.bind(1, r.lease_id).bind(2, r.task_id).bind(3, r.worker_id).step();
  }
  const bool valid = reason.empty();
  if (!holder && !(lapsed && valid)) {
    tx.commit();
    if (!t.known) return {Intake::kDropped, "unknown task"};
    if (lapsed) return {Intake::kDropped, "invalid late result"};
    if (t.status == "done" && t.lease == r.lease_id && t.owner.empty()) return {Intake::kDropped, "duplicate result"};
    return {Intake::kDropped, "not the lease holder"};
  }
  if (t.kind == "rollout") {
    const IntakeOutcome out = recordRollout(r, t.attempts, holder, reason, now, max_attempts);
    tx.commit();
    return out;
  }
  const std::int64_t result_id = insertResult(db_, r, holder && valid, reason, now);
  IntakeOutcome out;
  if (holder && valid) {
    Stmt done(db_, "UPDATE task SET status = 'done', result_id = ?1, lease_owner = NULL WHERE id = ?2");
    done.bind(1, result_id).bind(2, r.task_id).step();
    Stmt worker(db_, "UPDATE worker SET tasks_done = tasks_done + 1 WHERE id = ?1");
    worker.bind(1, r.worker_id).step();
    if (t.kind == "optimize") maybeQueueRefine(db_, t.point);
    out.intake = Intake::kCounted;
  } else if (holder) {
    // An invalid result ends its lease and costs an attempt: one stored row per lease,
    // however often it is sent.
    if (endRejectedLease(db_, r.task_id, t.attempts, max_attempts, reason)) maybeQueueRefine(db_, t.point);
    out = {Intake::kRejected, reason};
  } else {
    Stmt used(db_, "UPDATE lapsed_lease SET result_id = ?1 WHERE lease_id = ?2");
    used.bind(1, result_id).bind(2, r.lease_id).step();
    out = {Intake::kStale, "lapsed lease"};
  }
  tx.commit();
  return out;
}

void Store::addDropped(const std::string& reason, long long count, const std::string& last_peer, double now) {
  Tx tx(*this);
  Stmt s(db_,
         "INSERT INTO dropped_message (reason, count, first_at, last_at, last_peer) VALUES (?1, ?2, ?3, ?3, ?4) "
         "ON CONFLICT(reason) DO UPDATE SET count = count + ?2, last_at = ?3, last_peer = ?4");
  s.bind(1, bounded(reason, 64)).bind(2, static_cast<std::int64_t>(count)).bind(3, now).bind(4, bounded(last_peer, 64));
  s.step();
  tx.commit();
}

std::vector<DroppedCount> Store::dropped() const {
  std::vector<DroppedCount> out;
  Stmt s(db_, "SELECT reason, count, last_at, last_peer FROM dropped_message ORDER BY count DESC, reason");
  while (s.step()) out.push_back({s.text(0), static_cast<long long>(s.integer(1)), s.real(2), s.text(3)});
  return out;
}

void Store::touchWorker(const std::string& id, const std::string& host, int pid,
                        const std::string& version, double now) {
  Stmt s(db_,
         "INSERT INTO worker (id, host, pid, version, first_seen, last_seen) VALUES "
         "(?1, ?2, ?3, ?4, ?5, ?5) ON CONFLICT(id) DO UPDATE SET last_seen = ?5, "
         "host = ?2, pid = ?3, version = ?4");
  Tx tx(*this);
  s.bind(1, bounded(id)).bind(2, bounded(host)).bind(3, pid).bind(4, bounded(version)).bind(5, now).step();
  tx.commit();
}

void Store::workerSeen(const std::string& id, double now) {
  Stmt s(db_, "UPDATE worker SET last_seen = ?2 WHERE id = ?1");
  Tx tx(*this);
  s.bind(1, id).bind(2, now).step();
  tx.commit();
}

int Store::workersSeenSince(double since) const {
  Stmt s(db_, "SELECT COUNT(*) FROM worker WHERE last_seen >= ?1");
  s.bind(1, since).step();
  return static_cast<int>(s.integer(0));
}

Progress Store::progress() const {
  Progress p;
  {
    Stmt s(db_, "SELECT kind = 'rollout', status, COUNT(*) FROM task GROUP BY kind = 'rollout', status");
    while (s.step()) {
      const bool rollout = s.integer(0) != 0;
      const std::string status = s.text(1);
      const int n = static_cast<int>(s.integer(2));
      (rollout ? p.rollouts_total : p.tasks_total) += n;
      if (status == "pending") (rollout ? p.rollouts_pending : p.tasks_pending) = n;
      if (status == "leased") (rollout ? p.rollouts_leased : p.tasks_leased) = n;
      if (status == "done") (rollout ? p.rollouts_done : p.tasks_done) = n;
      if (status == "failed") (rollout ? p.rollouts_failed : p.tasks_failed) = n;
    }
    Stmt walked(db_, "SELECT COALESCE(SUM(walked), 0) FROM rollout");
    walked.step();
    p.rollouts_walked = static_cast<int>(walked.integer(0));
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

std::vector<std::pair<std::string, int>> Store::resultsByWorkerSince(double since) const {
  std::vector<std::pair<std::string, int>> out;
  Stmt s(db_,
         "SELECT COALESCE(worker_id, ''), COUNT(*) FROM result WHERE counted = 1 AND received_at >= ?1 "
         "GROUP BY worker_id ORDER BY worker_id");
  s.bind(1, since);
  while (s.step()) out.emplace_back(s.text(0), static_cast<int>(s.integer(1)));
  return out;
}

std::vector<PointSummary> Store::pointSummaries() const {
  std::vector<PointSummary> out;
  Stmt s(db_,
         "SELECT pt.id, pt.ks, pt.kt, "
         "(SELECT COUNT(*) FROM task t WHERE t.point_id = pt.id AND t.kind = 'optimize'), "
         "(SELECT COUNT(*) FROM task t WHERE t.point_id = pt.id AND t.kind != 'rollout' AND t.status = 'done'), "
         "(SELECT COUNT(*) FROM task t WHERE t.point_id = pt.id AND t.kind != 'rollout' AND t.status = 'failed'), "
         "(SELECT COUNT(*) FROM task t WHERE t.point_id = pt.id AND t.kind != 'rollout' "
         "AND t.status IN ('pending', 'leased')), "
         "(SELECT COUNT(*) FROM result r JOIN task t ON t.id = r.task_id WHERE t.point_id = pt.id "
         "AND t.kind != 'rollout' AND r.counted = 1 AND r.converged = 1), "
         "b.cost, pt.origin, pt.round FROM point pt LEFT JOIN best_per_point b ON b.point_id = pt.id ORDER BY pt.id");
  while (s.step()) {
    PointSummary p;
    p.point_id = s.integer(0);
    p.ks = s.real(1);
    p.kt = s.real(2);
    p.starts = static_cast<int>(s.integer(3));
    p.done = static_cast<int>(s.integer(4));
    p.failed = static_cast<int>(s.integer(5));
    p.open = static_cast<int>(s.integer(6));
    p.converged = static_cast<int>(s.integer(7));
    if (!s.isNull(8)) p.best_cost = s.real(8);
    p.origin = s.text(9);
    p.round = static_cast<int>(s.integer(10));
    out.push_back(p);
  }
  return out;
}

std::vector<ResultTime> Store::resultTimes() const {
  std::vector<ResultTime> out;
  Stmt s(db_,
         "SELECT t.kind, COALESCE(r.worker_id, ''), r.converged, COALESCE(r.seconds, 0), r.received_at "
         "FROM result r JOIN task t ON t.id = r.task_id WHERE r.counted = 1 AND t.kind != 'rollout' ORDER BY r.id");
  while (s.step()) out.push_back({s.text(0), s.text(1), s.integer(2) != 0, s.real(3), s.real(4)});
  return out;
}

std::vector<WorkerRow> Store::workers() const {
  std::vector<WorkerRow> out;
  Stmt s(db_,
         "SELECT id, COALESCE(host, ''), COALESCE(version, ''), COALESCE(pid, 0), first_seen, last_seen, "
         "tasks_done FROM worker ORDER BY first_seen, id");
  while (s.step())
    out.push_back({s.text(0), s.text(1), s.text(2), static_cast<int>(s.integer(3)), s.real(4), s.real(5),
                   static_cast<int>(s.integer(6))});
  return out;
}

std::vector<BestRow> Store::bestPerPoint() const {
  std::vector<BestRow> rows;
  Stmt s(db_,
         "SELECT b.point_id, b.result_id, b.ks, b.kt, b.cost, b.max_violation, "
         "b.max_violation_dense, b.kind, r.p, r.w, r.collocation FROM best_per_point b JOIN result r ON "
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
    b.collocation = s.doubles(10);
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

std::vector<StartCost> Store::convergedStarts() const {
  std::vector<StartCost> rows;
  Stmt s(db_,
         "SELECT t.point_id, r.id, t.kind, t.start_index, r.cost FROM result r JOIN task t ON t.id = r.task_id "
         "WHERE t.kind IN ('optimize', 'refine') AND r.counted = 1 AND r.converged = 1 ORDER BY t.point_id, r.id");
  while (s.step()) {
    StartCost c;
    c.point_id = s.integer(0);
    c.result_id = s.integer(1);
    c.kind = s.text(2) == "refine" ? TaskKind::kRefine : TaskKind::kOptimize;
    c.start_index = static_cast<int>(s.integer(3));
    c.cost = s.real(4);
    rows.push_back(c);
  }
  return rows;
}

int Store::maxRefineStart() const {
  Stmt s(db_, "SELECT COALESCE(MAX(start_index), 0) FROM task WHERE kind = 'refine'");
  s.step();
  return static_cast<int>(s.integer(0));
}

int Store::planRefines(std::int64_t sweep_id, const std::vector<PlannedRefine>& tasks) {
  Tx tx(*this);
  int added = 0;
  for (const PlannedRefine& r : tasks) {
    if (r.start_index < 1)
      throw std::invalid_argument("store: refine start index " + std::to_string(r.start_index) +
                                  " (1 or more; 0 is the point's own refine)");
    Stmt warm(db_, "SELECT 1 FROM result WHERE id = ?1 AND converged = 1 AND counted = 1");
    if (!warm.bind(1, r.warm_start_result).step())
      throw std::invalid_argument("store: refine warm start " + std::to_string(r.warm_start_result) +
                                  " is no converged result");
    Stmt insert(db_,
                "INSERT OR IGNORE INTO task (point_id, kind, start_index, seed, status, warm_start_result) "
                "VALUES (?1, 'refine', ?2, 0, 'pending', ?3)");
    insert.bind(1, r.point_id).bind(2, static_cast<std::int64_t>(r.start_index)).bind(3, r.warm_start_result).step();
    added += sqlite3_changes(db_) > 0 ? 1 : 0;
  }
  if (added > 0) {  // the sweep is open again until the new tasks are done
    Stmt open(db_, "UPDATE sweep SET completed_at = NULL WHERE id = ?1");
    open.bind(1, sweep_id).step();
  }
  tx.commit();
  return added;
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
         "SELECT d.point_id, d.result_id, d.kept, d.branch, d.reason, pt.ks, pt.kt, r.cost, r.p, r.w, r.collocation "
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
    d.collocation = s.doubles(10);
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

std::optional<SweepInfo> Store::sweep() const {
  Stmt s(db_,
         "SELECT id, config_text, config_hash, cost, solver, completed_at, urdf_text, urdf_hash FROM sweep "
         "ORDER BY id LIMIT 1");
  if (!s.step()) return std::nullopt;
  SweepInfo i;
  i.id = s.integer(0);
  i.config_text = s.text(1);
  i.config_hash = s.text(2);
  i.cost = s.text(3);
  i.solver = s.text(4);
  i.completed = !s.isNull(5);
  i.urdf_text = s.text(6);
  i.urdf_hash = s.text(7);
  return i;
}

int Store::planRollouts(const std::string& settings_hash, const std::string& settings_toml,
                        const std::vector<RolloutPlan>& plans, double now) {
  Tx tx(*this);
  Stmt settings(db_, "INSERT OR IGNORE INTO rollout_settings (hash, toml, created_at) VALUES (?1, ?2, ?3)");
  settings.bind(1, settings_hash).bind(2, settings_toml).bind(3, now).step();
  // Withdraw what other settings still have pending.
  Stmt withdraw_req(db_,
                    "DELETE FROM rollout_request WHERE settings_hash != ?1 AND task_id IN (SELECT id FROM task "
                    "WHERE kind = 'rollout' AND status = 'pending')");
  withdraw_req.bind(1, settings_hash).step();
  Stmt withdraw(db_,
                "DELETE FROM task WHERE kind = 'rollout' AND status = 'pending' AND id NOT IN (SELECT task_id FROM "
                "rollout_request)");
  withdraw.step();
  Stmt next_index(db_, "SELECT COALESCE(MAX(start_index), -1) + 1 FROM task WHERE kind = 'rollout'");
  next_index.step();
  std::int64_t start_index = next_index.integer(0);
  int added = 0;
  for (const RolloutPlan& r : plans) {
    Stmt known(db_, "SELECT 1 FROM rollout_request WHERE settings_hash = ?1 AND plan_key = ?2");
    if (known.bind(1, settings_hash).bind(2, r.key).step()) continue;
    Stmt task(db_,
              "INSERT INTO task (point_id, kind, start_index, seed, status) VALUES (?1, 'rollout', ?2, 0, 'pending')");
    if (r.point_id) task.bind(1, *r.point_id);
    else task.bindNull(1);
    task.bind(2, start_index++).step();
    const std::int64_t task_id = sqlite3_last_insert_rowid(db_);
    Stmt req(db_,
             "INSERT INTO rollout_request (task_id, settings_hash, plan_key, ks, kt, point_id, source, learner, spec, "
             "steps, p, w, log) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)");
    req.bind(1, task_id).bind(2, settings_hash).bind(3, r.key).bind(4, r.ks).bind(5, r.kt);
    if (r.point_id) req.bind(6, *r.point_id);
    else req.bindNull(6);
    req.bind(7, r.source);
    if (r.learner.empty()) req.bindNull(8);
    else req.bind(8, r.learner);
    if (r.spec.empty()) req.bindNull(9);
    else req.bind(9, r.spec);
    req.bind(10, r.steps).bind(11, r.p).bind(12, r.w).bind(13, r.log ? 1 : 0).step();
    ++added;
  }
  tx.commit();
  return added;
}

std::vector<RolloutLogRow> Store::rolloutLogs() const {
  std::vector<RolloutLogRow> out;
  Stmt s(db_,
         "SELECT l.rollout_id, r.ks, r.kt, r.source, COALESCE(r.learner, ''), r.walked, COALESCE(r.cause, ''), "
         "l.dt_s, l.sole_heel_x, l.sole_toe_x, l.data FROM rollout_log l JOIN rollout r ON r.id = l.rollout_id "
         "ORDER BY l.rollout_id");
  while (s.step()) {
    RolloutLogRow row;
    row.rollout_id = s.integer(0);
    row.ks = s.real(1);
    row.kt = s.real(2);
    row.source = s.text(3);
    row.learner = s.text(4);
    row.walked = s.integer(5) != 0;
    row.cause = s.text(6);
    row.dt_s = s.real(7);
    row.sole_heel_x = s.real(8);
    row.sole_toe_x = s.real(9);
    row.data = s.doubles(10);
    out.push_back(std::move(row));
  }
  return out;
}

std::vector<RolloutRow> Store::rollouts() const {
  std::vector<RolloutRow> out;
  Stmt s(db_,
         "SELECT id, task_id, ks, kt, point_id, source, COALESCE(learner, ''), COALESCE(spec, ''), steps, walked, "
         "fell_at_s, COALESCE(cause, ''), max_base_x_error, max_base_height_error, max_pitch_error, max_slip, "
         "max_touchdown_error, cop_rms, cop_max, max_torque_ratio, saturated_fraction, realtime_factor, "
         "settings_hash, COALESCE(worker_id, ''), COALESCE(seconds, 0) FROM rollout ORDER BY id");
  while (s.step()) {
    RolloutRow r;
    r.id = s.integer(0);
    r.task_id = s.integer(1);
    r.ks = s.real(2);
    r.kt = s.real(3);
    if (!s.isNull(4)) r.point_id = s.integer(4);
    r.source = s.text(5);
    r.learner = s.text(6);
    r.spec = s.text(7);
    r.steps = static_cast<int>(s.integer(8));
    RolloutRecord& o = r.outcome;
    o.walked = s.integer(9) != 0;
    if (!s.isNull(10)) o.fell_at_s = s.real(10);
    o.cause = s.text(11);
    for (int i = 0; i < kNumRolloutMetrics; ++i)
      o.*kRolloutMetrics[i] = s.isNull(12 + i) ? std::numeric_limits<double>::quiet_NaN() : s.real(12 + i);
    r.settings_hash = s.text(22);
    r.worker_id = s.text(23);
    r.seconds = s.real(24);
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<RolloutSummaryRow> Store::rolloutSummary() const {
  std::vector<RolloutSummaryRow> out;
  Stmt s(db_,
         "SELECT source, COALESCE(learner, ''), settings_hash, rollouts, walked, success_rate FROM rollout_summary "
         "ORDER BY settings_hash, source, learner");
  while (s.step())
    out.push_back({s.text(0), s.text(1), s.text(2), static_cast<int>(s.integer(3)), static_cast<int>(s.integer(4)),
                   s.real(5)});
  return out;
}

std::vector<PointRow> Store::points() const {
  std::vector<PointRow> out;
  Stmt s(db_, "SELECT id, idx, ks, kt, origin, round FROM point ORDER BY idx");
  while (s.step())
    out.push_back({s.integer(0), static_cast<int>(s.integer(1)), s.real(2), s.real(3), s.text(4),
                   static_cast<int>(s.integer(5))});
  return out;
}

std::vector<AdaptiveRoundRow> Store::adaptiveRounds() const {
  std::vector<AdaptiveRoundRow> out;
  Stmt s(db_,
         "SELECT round, planned_at, criterion, learner, training_points, held_out_points, held_out_max_violation, "
         "held_out_median_violation, points, COALESCE(stop_reason, '') FROM adaptive_round ORDER BY round");
  while (s.step()) {
    AdaptiveRoundRow r;
    r.round = static_cast<int>(s.integer(0));
    r.planned_at = s.real(1);
    r.criterion = s.text(2);
    r.learner = s.text(3);
    r.training_points = static_cast<int>(s.integer(4));
    r.held_out_points = static_cast<int>(s.integer(5));
    if (!s.isNull(6)) r.held_out_max_violation = s.real(6);
    if (!s.isNull(7)) r.held_out_median_violation = s.real(7);
    r.points = static_cast<int>(s.integer(8));
    r.stop_reason = s.text(9);
    out.push_back(r);
  }
  return out;
}

int Store::planRound(std::int64_t sweep_id, const AdaptiveRoundRow& row, const std::vector<PlannedPoint>& points) {
  if (row.round < 1) throw std::logic_error("store: adaptive round " + std::to_string(row.round));
  if (row.points != static_cast<int>(points.size()))
    throw std::logic_error("store: adaptive round row counts " + std::to_string(row.points) + " points, " +
                           std::to_string(points.size()) + " given");
  Tx tx(*this);
  {
    // A round that added points is never planned again (a resume continues after it); a row
    // that only recorded why the rounds ended is replaced (a resume may allow more rounds).
    Stmt prev(db_, "SELECT points FROM adaptive_round WHERE round = ?1");
    prev.bind(1, static_cast<std::int64_t>(row.round));
    if (prev.step() && prev.integer(0) > 0)
      throw std::logic_error("store: adaptive round " + std::to_string(row.round) + " is already planned");
  }
  Stmt del(db_, "DELETE FROM adaptive_round WHERE round >= ?1 AND points = 0");
  del.bind(1, static_cast<std::int64_t>(row.round)).step();
  Stmt ins(db_,
           "INSERT INTO adaptive_round (round, sweep_id, planned_at, criterion, learner, training_points, "
           "held_out_points, held_out_max_violation, held_out_median_violation, points, stop_reason) VALUES "
           "(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)");
  ins.bind(1, static_cast<std::int64_t>(row.round)).bind(2, sweep_id).bind(3, row.planned_at).bind(4, row.criterion)
      .bind(5, row.learner).bind(6, static_cast<std::int64_t>(row.training_points))
      .bind(7, static_cast<std::int64_t>(row.held_out_points));
  if (row.held_out_max_violation) ins.bind(8, *row.held_out_max_violation);
  if (row.held_out_median_violation) ins.bind(9, *row.held_out_median_violation);
  ins.bind(10, static_cast<std::int64_t>(row.points));
  if (!row.stop_reason.empty()) ins.bind(11, row.stop_reason);
  ins.step();
  std::int64_t idx = 0;
  {
    Stmt next(db_, "SELECT COALESCE(MAX(idx) + 1, 0) FROM point WHERE sweep_id = ?1");
    next.bind(1, sweep_id).step();
    idx = next.integer(0);
  }
  const std::int64_t first = idx;
  for (const PlannedPoint& p : points) {
    Stmt insert(db_, "INSERT INTO point (sweep_id, idx, ks, kt, origin, round) VALUES (?1, ?2, ?3, ?4, 'adaptive', ?5)");
    insert.bind(1, sweep_id).bind(2, idx).bind(3, p.ks).bind(4, p.kt).bind(5, static_cast<std::int64_t>(row.round))
        .step();
    const std::int64_t pid = sqlite3_last_insert_rowid(db_);
    for (std::size_t k = 0; k < p.seeds.size(); ++k) {
      Stmt t(db_, "INSERT INTO task (point_id, kind, start_index, seed, status) VALUES (?1, 'optimize', ?2, ?3, 'pending')");
      t.bind(1, pid).bind(2, static_cast<std::int64_t>(k)).bind(3, static_cast<std::int64_t>(p.seeds[k])).step();
    }
    ++idx;
  }
  if (!points.empty()) {  // the sweep is open again until the round's tasks are done
    Stmt open(db_, "UPDATE sweep SET completed_at = NULL WHERE id = ?1");
    open.bind(1, sweep_id).step();
  }
  tx.commit();
  return static_cast<int>(first);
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
  Tx tx(*this);
  Stmt s(db_, "UPDATE sweep SET completed_at = ?1 WHERE id = ?2");
  s.bind(1, now).bind(2, sweep_id).step();
  tx.commit();
}

std::vector<FailedTask> Store::failedTasks() const {
  std::vector<FailedTask> out;
  Stmt s(db_,
         "SELECT t.id, COALESCE(rr.ks, pt.ks), COALESCE(rr.kt, pt.kt), t.kind, t.attempts, "
         "COALESCE(t.failure_reason, '') FROM task t LEFT JOIN point pt ON pt.id = t.point_id "
         "LEFT JOIN rollout_request rr ON rr.task_id = t.id WHERE t.status = 'failed' ORDER BY t.id");
  while (s.step())
    out.push_back({s.integer(0), s.real(1), s.real(2), s.text(3), static_cast<int>(s.integer(4)), s.text(5)});
  return out;
}

int Store::requireDense(double dense_tol) {
  Tx tx(*this);
  Stmt update(db_,
              "UPDATE result SET converged = 0 WHERE converged = 1 AND collocation IS NULL AND "
              "(max_violation_dense IS NULL OR max_violation_dense > ?1)");
  update.bind(1, dense_tol).step();
  const int n = sqlite3_changes(db_);
  tx.commit();
  return n;
}

int Store::retryFailed(std::optional<std::int64_t> task_id) {
  Tx tx(*this);
  if (task_id) {
    Stmt find(db_, "SELECT status FROM task WHERE id = ?1");
    if (!find.bind(1, *task_id).step())
      throw std::invalid_argument("database '" + path_ + "' has no task " + std::to_string(*task_id));
    if (find.text(0) != "failed")
      throw std::invalid_argument("task " + std::to_string(*task_id) + " of database '" + path_ + "' is " +
                                  find.text(0) + ", not failed; only failed tasks are retried");
  }
  Stmt retry(db_,
             "UPDATE task SET status = 'pending', attempts = 0, failure_reason = NULL, lease_owner = NULL, "
             "lease_expiry = NULL WHERE status = 'failed' AND (?1 IS NULL OR id = ?1)");
  if (task_id) retry.bind(1, *task_id);
  else retry.bindNull(1);
  retry.step();
  const int n = sqlite3_changes(db_);
  if (n > 0) exec("UPDATE sweep SET completed_at = NULL");
  tx.commit();
  return n;
}

}  // namespace gaitsweep::store
