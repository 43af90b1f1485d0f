#pragma once
/// \file
/// `gaitsweep dashboard`: a live web page of a running or finished sweep, and the JSON
/// endpoints it polls (documented in the README, usable by scripts):
///
///   GET /                 the page (its scripts and style from /assets/)
///   GET /api/progress     tasks, results, rollouts, throughput and ETA
///   GET /api/points       per task point: starts, done, failed, open, converged, best cost
///   GET /api/solve_times  per counted result: kind, seconds, converged
///   GET /api/workers      per worker: host, pid, last seen, alive, results in the last minute
///   GET /api/failures     tasks failed for good (with reasons) and dropped messages
///   GET /api/report       the report beside the database (<db>.report), once it exists
///   GET /report/…         that report's page and figures
///
/// Anything else is 404. The database is opened read-only (no lock, no write, no checkpoint):
/// the dashboard never blocks or changes a sweep. Every value reaches the page as JSON and is
/// shown as text; the page is served with a Content-Security-Policy that allows no inline code.

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "gaitsweep/pipeline/status.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::dashboard {

struct Endpoint {
  std::string host = "127.0.0.1";
  int port = 8080;  //!< 0: any free port
};

/// "HOST:PORT" (or "[v6]:PORT"). Throws std::invalid_argument naming --bind and the value.
Endpoint parseBind(const std::string& text);

struct Options {
  std::string db_path;
  Endpoint bind;
  double poll_seconds = 2.0;   //!< how often the page refreshes
  double alive_seconds = pipeline::kAliveSeconds;  //!< a worker seen within this is alive (as `status` says)
  std::string report_dir;      //!< "": <db>.report
};

// The endpoints' bodies (the server's and the tests').
nlohmann::json progressJson(const store::Store& db, double now);
nlohmann::json pointsJson(const store::Store& db);
nlohmann::json solveTimesJson(const store::Store& db);
nlohmann::json workersJson(const store::Store& db, double now, double alive_seconds);
nlohmann::json failuresJson(const store::Store& db);
nlohmann::json reportJson(const std::string& report_dir);

class Server {
 public:
  /// Opens the database read-only and binds the address; throws std::invalid_argument naming
  /// the database (missing, not a gaitsweep database) or the address (in use, not local).
  explicit Server(const Options& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;
  void start();          //!< serves on a thread of its own
  void stop();           //!< idempotent
  bool running() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gaitsweep::dashboard
