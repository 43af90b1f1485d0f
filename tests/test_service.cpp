// The sweep service with real processes on loopback (ephemeral ports): worker and
// coordinator killed with SIGKILL, hostile bytes, rejected results, and a real-solver sweep.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <zmq.hpp>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/coordinator/coordinator.hpp"
#include "gaitsweep/proto/wire.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep {
namespace {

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

  std::string writeConfig(const std::string& sweep, int ks_points, int kt_points) {
    const std::string path = dir + "/sweep.toml";
    std::ofstream(path) << "[robot]\nurdf = \"" << GAITSWEEP_SOURCE_DIR << "/models/biped6.urdf\"\n"
                        << "[sweep]\n" << sweep << "\nheartbeat_seconds = 0.1\nliveness = 3\n"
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

  static pid_t spawn(const std::vector<std::string>& args) {
    const pid_t pid = fork();
    if (pid == 0) {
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

  /// Runs a SQL query on the database with the plain sqlite3 API: first column, first row.
  static long long scalar(const std::string& db_path, const std::string& sql) {
    sqlite3* db = nullptr;
    sqlite3_open(db_path.c_str(), &db);
    sqlite3_stmt* s = nullptr;
    long long v = -1;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW)
      v = sqlite3_column_int64(s, 0);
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
  store::Store db;
  coordinator::Coordinator coord;
  std::string endpoint;
  std::atomic<bool> stop{false};
  std::atomic<bool> complete{false};
  std::thread thread;
  InProcessCoordinator(const std::string& db_path, const config::Config& cfg,
                       const std::string& curve_dir = "")
      : db(db_path), coord(db, cfg, coordinator::optionsFrom(cfg, "tcp://127.0.0.1:*", curve_dir)), endpoint(coord.bind()) {
    thread = std::thread([this] { complete = coord.serve(stop); });
  }
  ~InProcessCoordinator() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  bool waitComplete(std::chrono::seconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (!complete && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
    return complete;
  }
};

TEST_F(ServiceTest, KilledWorkerStillCompletesEveryTaskExactlyOnce) {
  const config::Config cfg = config::loadConfig(
      writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.2\nstarts_per_point = 2", 3, 2));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  const pid_t victim = spawnWorker(c.endpoint, "victim");
  const pid_t survivor = spawnWorker(c.endpoint, "survivor");
  // Kill the victim while it holds a lease.
  for (int i = 0; i < 200 && scalar(db, "SELECT COUNT(*) FROM task WHERE status = 'leased' AND "
                                        "lease_owner = 'victim'") < 1; ++i)
    std::this_thread::sleep_for(20ms);
  kill(victim, SIGKILL);
  waitpid(victim, nullptr, 0);
  ASSERT_TRUE(c.waitComplete(60s));
  reap(survivor);
  expectEveryTaskOnce(db);
  EXPECT_GE(scalar(db, "SELECT MAX(attempts) FROM task"), 1) << "the victim's lease expired";
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE synthetic = 0"), 0);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM best_per_point"), 6);
}

TEST_F(ServiceTest, PrefetchedLeasesStayAliveWhileQueued) {
  // Lease = 0.1 s × 3; each task takes 0.25 s, so the fourth held task waits 0.75 s: it
  // survives only because the worker's heartbeats renew every lease it holds.
  const config::Config cfg = config::loadConfig(
      writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.25\nstarts_per_point = 3", 2, 1));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  const pid_t w = spawn({"gaitsweep", "worker", "--connect", c.endpoint, "--id", "prefetcher",
                         "--prefetch", "4", "--give-up", "20"});
  ASSERT_TRUE(c.waitComplete(60s));
  reap(w);
  expectEveryTaskOnce(db);
  EXPECT_EQ(scalar(db, "SELECT MAX(attempts) FROM task"), 0) << "no held lease expired";
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result"), 8) << "6 starts + 2 refines, no duplicates";
}

TEST_F(ServiceTest, KilledCoordinatorResumesWithNothingLostOrDuplicated) {
  const std::string config = writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.1\nstarts_per_point = 3", 3, 3);
  const std::string db = dir + "/sweep.db";
  const std::string endpoint = freeEndpoint();  // the same port for both coordinator runs
  const pid_t first = spawn({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", endpoint});
  const pid_t w1 = spawnWorker(endpoint, "w1"), w2 = spawnWorker(endpoint, "w2");
  // Kill mid-sweep: after a few results are committed, long before all 48 tasks are done.
  for (int i = 0; i < 200 && scalar(db, "SELECT COUNT(*) FROM result WHERE counted = 1") < 4; ++i)
    std::this_thread::sleep_for(50ms);
  kill(first, SIGKILL);
  waitpid(first, nullptr, 0);
  const long long before = scalar(db, "SELECT COUNT(*) FROM result WHERE counted = 1");
  EXPECT_GT(before, 0) << "some results were committed before the kill";
  const pid_t second = spawn({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", endpoint});
  int status = 0;
  for (int i = 0; i < 600 && waitpid(second, &status, WNOHANG) == 0; ++i) std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the restarted coordinator completes";
  reap(w1);
  reap(w2);
  expectEveryTaskOnce(db);
  EXPECT_GE(scalar(db, "SELECT COUNT(*) FROM result WHERE counted = 1"), before);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM best_per_point"), 9);
}

TEST_F(ServiceTest, SigtermStopsCoordinatorAndWorkerGracefully) {
  const std::string config = writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.2\nstarts_per_point = 4", 2, 2);
  const std::string db = dir + "/sweep.db";
  const std::string endpoint = freeEndpoint();
  const pid_t coord = spawn({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", endpoint});
  const pid_t worker = spawnWorker(endpoint, "w");
  // Stop mid-sweep: once the first result is committed (20 tasks of 0.2 s remain far from done).
  for (int i = 0; i < 200 && scalar(db, "SELECT COUNT(*) FROM result") < 1; ++i) std::this_thread::sleep_for(50ms);
  kill(coord, SIGTERM);
  kill(worker, SIGTERM);
  int cs = 0, ws = 0;
  for (int i = 0; i < 50 && waitpid(coord, &cs, WNOHANG) == 0; ++i) std::this_thread::sleep_for(100ms);
  for (int i = 0; i < 50 && waitpid(worker, &ws, WNOHANG) == 0; ++i) std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(WIFEXITED(cs)) << "the coordinator exits on SIGTERM";
  EXPECT_EQ(WEXITSTATUS(cs), 130) << "stopped, not complete";
  ASSERT_TRUE(WIFEXITED(ws)) << "the worker exits on SIGTERM";
  EXPECT_EQ(WEXITSTATUS(ws), 0);
  EXPECT_GT(scalar(db, "SELECT COUNT(*) FROM result WHERE counted = 1"), 0);
  EXPECT_GT(scalar(db, "SELECT COUNT(*) FROM task WHERE status != 'done'"), 0) << "stopped mid-sweep";
}

TEST_F(ServiceTest, HostileBytesLeaveTheCoordinatorServing) {
  const config::Config cfg = config::loadConfig(writeConfig("solver = \"synthetic\"\nstarts_per_point = 1", 2, 1));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  zmq::context_t ctx;
  zmq::socket_t evil(ctx, zmq::socket_type::dealer);
  evil.set(zmq::sockopt::linger, 0);
  evil.connect(c.endpoint);
  const std::string garbage = "\xde\xad\xbe\xef\xff\xff\xff\xff\xff\x01";
  wire::Envelope hello;
  hello.mutable_hello()->set_worker_id("evil");
  const std::string good = proto::encode(hello);
  wire::Envelope wrong = hello;
  wrong.set_protocol_version(99);
  evil.send(zmq::buffer(garbage));
  evil.send(zmq::buffer(good.substr(0, good.size() / 2)));
  evil.send(zmq::buffer(wrong.SerializeAsString()));
  wire::Envelope assignment;  // out of protocol: workers never send assignments
  assignment.mutable_assignment()->set_task_id(1);
  evil.send(zmq::buffer(proto::encode(assignment)));
  evil.send(zmq::str_buffer("a"), zmq::send_flags::sndmore);  // a multi-part frame
  evil.send(zmq::str_buffer("b"));
  // Oversized: ZMQ_MAXMSGSIZE drops it and disconnects that peer.
  zmq::socket_t big(ctx, zmq::socket_type::dealer);
  big.set(zmq::sockopt::linger, 0);
  big.connect(c.endpoint);
  big.send(zmq::buffer(std::string(proto::kMaxMessageBytes + 100, 'x')));
  std::this_thread::sleep_for(300ms);
  EXPECT_GE(c.coord.counters().dropped, 4);
  // Still serving: a real worker completes the sweep.
  const pid_t w = spawnWorker(c.endpoint, "honest");
  EXPECT_TRUE(c.waitComplete(60s));
  reap(w);
  expectEveryTaskOnce(db);
}

TEST_F(ServiceTest, NaNAndWrongSizeResultsAreRejectedAndRecorded) {
  const config::Config cfg = config::loadConfig(writeConfig("solver = \"synthetic\"\nstarts_per_point = 1", 1, 1));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  zmq::context_t ctx;
  zmq::socket_t fake(ctx, zmq::socket_type::dealer);
  fake.set(zmq::sockopt::linger, 0);
  fake.set(zmq::sockopt::routing_id, std::string("fake"));
  fake.connect(c.endpoint);
  const auto send = [&](const wire::Envelope& e) { fake.send(zmq::buffer(proto::encode(e))); };
  const auto receive = [&](wire::Envelope::BodyCase want) {
    for (int i = 0; i < 100; ++i) {
      zmq::message_t m;
      if (fake.recv(m, zmq::recv_flags::dontwait)) {
        proto::Decoded d = proto::decode(m.data(), m.size());
        if (d.ok() && d.envelope.body_case() == want) return d.envelope;
      } else {
        std::this_thread::sleep_for(20ms);
      }
    }
    ADD_FAILURE() << "no message of the wanted kind";
    return wire::Envelope{};
  };
  wire::Envelope hello, ready;
  hello.mutable_hello()->set_worker_id("fake");
  ready.mutable_ready();
  send(hello);
  receive(wire::Envelope::kWelcome);
  send(ready);
  const wire::Assignment a = receive(wire::Envelope::kAssignment).assignment();
  wire::Envelope bad;
  bad.mutable_result()->set_task_id(a.task_id());
  bad.mutable_result()->set_lease_id(a.lease_id());
  bad.mutable_result()->set_solver_status("success");
  bad.mutable_result()->set_cost(std::nan(""));
  for (int i = 0; i < 192; ++i) bad.mutable_result()->add_p(0.0);
  send(bad);
  const wire::Ack nan_ack = receive(wire::Envelope::kAck).ack();
  EXPECT_FALSE(nan_ack.accepted());
  EXPECT_NE(nan_ack.reason().find("non-finite"), std::string::npos);
  wire::Envelope short_p = bad;
  short_p.mutable_result()->set_cost(1.0);
  short_p.mutable_result()->mutable_p()->Truncate(10);
  send(short_p);
  const wire::Ack size_ack = receive(wire::Envelope::kAck).ack();
  EXPECT_FALSE(size_ack.accepted());
  EXPECT_NE(size_ack.reason().find("expected 192"), std::string::npos);
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE rejected_reason IS NOT NULL"), 2);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM task WHERE status = 'done'"), 0);
  EXPECT_EQ(c.coord.counters().results_rejected, 2);
}

TEST_F(ServiceTest, CurveAdmitsOnlyWorkersWithAnAllowedKey) {
  const std::string keys = dir + "/keys", rogue = dir + "/rogue";
  int status = 0;
  const pid_t k1 = spawn({"gaitsweep", "keygen", "--out", keys, "--name", "coordinator", "--name", "worker"});
  waitpid(k1, &status, 0);
  ASSERT_EQ(WEXITSTATUS(status), 0);
  const pid_t k2 = spawn({"gaitsweep", "keygen", "--out", rogue, "--name", "rogue"});
  waitpid(k2, &status, 0);
  ASSERT_EQ(WEXITSTATUS(status), 0);
  std::filesystem::copy_file(keys + "/coordinator.pub", rogue + "/coordinator.pub");
  EXPECT_EQ(std::filesystem::status(keys + "/worker.key").permissions() & std::filesystem::perms::others_read,
            std::filesystem::perms::none);

  const config::Config cfg = config::loadConfig(writeConfig("solver = \"synthetic\"\nstarts_per_point = 1", 2, 1));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg, keys);
  const pid_t intruder = spawn({"gaitsweep", "worker", "--connect", c.endpoint, "--id", "intruder",
                                "--curve-dir", rogue, "--key", "rogue", "--give-up", "3"});
  std::this_thread::sleep_for(1500ms);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result"), 0) << "no task for a worker without an allowed key";
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM worker"), 0);
  EXPECT_GT(c.coord.counters().handshakes_refused, 0);
  const pid_t honest = spawn({"gaitsweep", "worker", "--connect", c.endpoint, "--id", "honest",
                              "--curve-dir", keys, "--give-up", "20"});
  EXPECT_TRUE(c.waitComplete(60s));
  reap(honest);
  reap(intruder);
  expectEveryTaskOnce(db);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM worker WHERE id = 'honest'"), 1);
}

TEST_F(ServiceTest, RealSolverSweepOfATinyGridHasOneBestRowPerPoint) {
  const config::Config cfg = config::loadConfig(writeConfig("solver = \"ipopt\"\nstarts_per_point = 1", 2, 1));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  const pid_t w = spawnWorker(c.endpoint, "real");
  ASSERT_TRUE(c.waitComplete(120s));
  reap(w);
  expectEveryTaskOnce(db);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM best_per_point"), 2);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM best_per_point WHERE kind = 'refine'"), 2);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE synthetic = 1"), 0);
  EXPECT_EQ(scalar(db, "SELECT MIN(length(p)) FROM result WHERE counted = 1"), 192 * 8);
}

}  // namespace
}  // namespace gaitsweep
