#pragma once
// Shared fixtures of the service tests: a temporary folder, configs, spawned gaitsweep
// processes, read-only SQL probes, an in-process coordinator and a scriptable test peer (a
// hostile or a well-behaved client of the real coordinator).

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <zmq.hpp>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/coordinator/coordinator.hpp"
#include "gaitsweep/proto/wire.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::testing {

using namespace std::chrono_literals;

struct ServiceTest : ::testing::Test {
  std::string dir;
  void SetUp() override {
    dir = (std::filesystem::temp_directory_path() /
           ("gaitsweep-service-" + std::to_string(std::random_device{}())))
              .string();
    std::filesystem::create_directories(dir);
  }
  void TearDown() override { std::filesystem::remove_all(dir); }

  std::string writeConfig(const std::string& sweep, int ks_points, int kt_points, double heartbeat = 0.1,
                          int liveness = 3, const std::string& urdf = GAITSWEEP_SOURCE_DIR "/models/biped6.urdf",
                          const std::string& name = "sweep.toml") {
    const std::string path = dir + "/" + name;
    std::ofstream(path) << "[robot]\nurdf = \"" << urdf << "\"\n"
                        << "[sweep]\n" << sweep << "\nheartbeat_seconds = " << heartbeat
                        << "\nliveness = " << liveness << "\n"
                        << "[sweep.grid]\nks = {min = 0.0, max = 1.2, points = " << ks_points
                        << "}\nkt = {min = 0.5, max = 1.0, points = " << kt_points << "}\n";
    return path;
  }

  /// A loopback endpoint with a port that was free a moment ago (bind ":*", read it back).
  static std::string freeEndpoint() {
    zmq::context_t ctx;
    zmq::socket_t probe(ctx, zmq::socket_type::router);
    probe.bind("tcp://127.0.0.1:*");
    return probe.get(zmq::sockopt::last_endpoint);
  }

  /// Starts `gaitsweep ARGS...`; with `output`, its stdout and stderr go to that file.
  static pid_t spawn(const std::vector<std::string>& args, const std::string& output = "") {
    const pid_t pid = fork();
    if (pid == 0) {
      if (!output.empty()) {
        const int fd = ::open(output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, 1);
        dup2(fd, 2);
      }
      std::vector<char*> argv;
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(GAITSWEEP_BINARY, argv.data());
      _exit(127);
    }
    return pid;
  }
  static pid_t spawnWorker(const std::string& endpoint, const std::string& id) {
    return spawn({"gaitsweep", "worker", "--connect", endpoint, "--id", id, "--give-up", "20"});
  }
  static void reap(pid_t pid) {
    int status = 0;
    for (int i = 0; i < 100 && waitpid(pid, &status, WNOHANG) == 0; ++i) std::this_thread::sleep_for(50ms);
    if (waitpid(pid, &status, WNOHANG) == 0) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
    }
  }

  /// The exit code of a child within `seconds` (it is killed after), or nullopt when it did
  /// not exit by itself.
  static std::optional<int> exitCode(pid_t pid, double seconds) {
    int status = 0;
    for (double t = 0; t < seconds; t += 0.05) {
      if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      std::this_thread::sleep_for(50ms);
    }
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    return std::nullopt;
  }
  /// Runs `gaitsweep ARGS...` to its end; returns (exit code, its output).
  std::pair<int, std::string> run(const std::vector<std::string>& args, double seconds = 60) {
    const std::string out = dir + "/run-" + std::to_string(++runs_) + ".out";
    const std::optional<int> code = exitCode(spawn(args, out), seconds);
    return {code.value_or(-1), readFile(out)};
  }
  static std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  int runs_ = 0;

  /// Runs a SQL query on the database with the plain sqlite3 API, read-only (a probe must
  /// not create the file): first column, first row; -1 when there is none.
  static long long scalar(const std::string& db_path, const std::string& sql) {
    sqlite3* db = nullptr;
    if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      sqlite3_close(db);
      return -1;
    }
    sqlite3_stmt* s = nullptr;
    long long v = -1;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW)
      v = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    sqlite3_close(db);
    return v;
  }
  /// The same for a text column ("" when there is none).
  static std::string scalarText(const std::string& db_path, const std::string& sql) {
    sqlite3* db = nullptr;
    if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      sqlite3_close(db);
      return "";
    }
    sqlite3_stmt* s = nullptr;
    std::string v;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW &&
        sqlite3_column_text(s, 0))
      v = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
    sqlite3_finalize(s);
    sqlite3_close(db);
    return v;
  }

  static void expectEveryTaskOnce(const std::string& db) {
    EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM task WHERE status != 'done'"), 0);
    EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM (SELECT task_id FROM result WHERE counted = 1 "
                         "GROUP BY task_id HAVING COUNT(*) != 1)"), 0);
    EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM task t WHERE NOT EXISTS (SELECT 1 FROM result r "
                         "WHERE r.task_id = t.id AND r.counted = 1)"), 0);
  }
};

/// A coordinator served from a thread of the test.
struct InProcessCoordinator {
  coordinator::Coordinator coord;
  store::Store db;
  std::string endpoint;
  std::atomic<bool> stop{false};
  std::atomic<bool> finished{false};
  std::atomic<coordinator::Outcome> outcome{coordinator::Outcome::kStopped};
  std::thread thread;
  InProcessCoordinator(const std::string& db_path, const config::Config& cfg, const std::string& curve_dir = "",
                       const std::function<void(coordinator::CoordinatorOptions&)>& tune = {})
      : coord(cfg, [&] {
          coordinator::CoordinatorOptions o = coordinator::optionsFrom(cfg, "tcp://127.0.0.1:*", curve_dir);
          if (tune) tune(o);
          return o;
        }()),
        db(db_path),
        endpoint(coord.endpoint()) {
    thread = std::thread([this] {
      outcome = coord.serve(db, stop);
      finished = true;
    });
  }
  ~InProcessCoordinator() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  bool complete() const { return finished && outcome == coordinator::Outcome::kComplete; }
  bool waitFinished(std::chrono::seconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (!finished && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
    return finished;
  }
  bool waitComplete(std::chrono::seconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (!finished && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
    return complete();
  }
};


/// A scriptable client of the real coordinator: a DEALER with a chosen routing id that
/// speaks the protocol as far as a test wants it to.
class TestPeer {
 public:
  TestPeer(zmq::context_t& ctx, const std::string& endpoint, const std::string& id, int rcvhwm = 1000)
      : socket_(ctx, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    if (!id.empty()) socket_.set(zmq::sockopt::routing_id, id);
    socket_.set(zmq::sockopt::rcvhwm, rcvhwm);
    socket_.connect(endpoint);
  }
  void send(const wire::Envelope& e) { socket_.send(zmq::buffer(proto::encode(e)), zmq::send_flags::dontwait); }
  void sendRaw(const std::string& bytes) { socket_.send(zmq::buffer(bytes), zmq::send_flags::dontwait); }
  /// The next message of kind `want` within `seconds` (others are skipped).
  std::optional<wire::Envelope> receive(wire::Envelope::BodyCase want, double seconds = 2.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      zmq::message_t m;
      if (socket_.recv(m, zmq::recv_flags::dontwait)) {
        proto::Decoded d = proto::decode(m.data(), m.size());
        if (d.ok() && d.envelope.body_case() == want) return std::move(d.envelope);
      } else {
        std::this_thread::sleep_for(5ms);
      }
    }
    return std::nullopt;
  }
  void hello(const std::string& id = "peer") {
    wire::Envelope e;
    e.mutable_hello()->set_worker_id(id);
    send(e);
  }
  /// Hello, Welcome, Ready(capacity) with the session token: a completed handshake.
  bool handshake(unsigned capacity = 1) {
    hello();
    const std::optional<wire::Envelope> w = receive(wire::Envelope::kWelcome);
    if (!w) return false;
    session = w->welcome().session();
    ready(capacity);
    return true;
  }
  void ready(unsigned capacity, std::optional<std::uint64_t> token = std::nullopt) {
    wire::Envelope e;
    e.mutable_ready()->set_capacity(capacity);
    e.mutable_ready()->set_session(token.value_or(session));
    send(e);
  }
  void heartbeat(const std::vector<std::uint64_t>& leases) {
    wire::Envelope e;
    for (const std::uint64_t l : leases) e.mutable_heartbeat()->add_held_lease_ids(l);
    if (leases.empty()) e.mutable_heartbeat();
    send(e);
  }
  /// A result of `n_p` parameters (192 by default) for a task and lease.
  static wire::Envelope result(std::uint64_t task, std::uint64_t lease, double cost, int n_p = 192) {
    wire::Envelope e;
    wire::Result* r = e.mutable_result();
    r->set_task_id(task);
    r->set_lease_id(lease);
    r->set_solver_status("success");
    r->set_cost(cost);
    r->set_synthetic(true);
    for (int i = 0; i < n_p; ++i) r->add_p(0.0);
    return e;
  }
  std::uint64_t session = 0;
  zmq::socket_t& socket() { return socket_; }

 private:
  zmq::socket_t socket_;
};

}  // namespace gaitsweep::testing
