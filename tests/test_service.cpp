// The sweep service with real processes on loopback (ephemeral ports): worker and
// coordinator killed with SIGKILL, hostile bytes, rejected results, and a real-solver sweep.

#include "service_fixture.hpp"

#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/solver.hpp"

namespace gaitsweep {
namespace {

using namespace std::chrono_literals;
using testing::InProcessCoordinator;
using testing::ServiceTest;
using testing::TestPeer;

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

// Rollout tasks are leased like any other: a worker killed in the middle of a Simbody
// rollout loses its lease, another worker walks the gait, and every rollout ends once.
TEST_F(ServiceTest, AWorkerKilledMidRolloutStillEndsEveryRolloutOnce) {
  const config::Config cfg = config::loadConfig(writeConfig("solver = \"synthetic\"\nstarts_per_point = 1", 2, 1));
  const std::string db = dir + "/sweep.db";
  {
    // A real optimum to walk (the workers' problem: the config's defaults).
    const std::unique_ptr<const config::Setup> setup = config::makeSetup(cfg);
    const gait::GaitProblem problem(setup->model, setup->trajectory, setup->cyclic, cfg.problem, {0.4, 0.8},
                                    gait::Cost::kVelocity);
    const gait::SolveResult solved = gait::solve(problem, cfg.start, 1);
    ASSERT_TRUE(solved.converged());
    sim::RolloutOptions settings = cfg.rollout;
    settings.steps = 3;
    std::vector<store::RolloutPlan> plans;
    for (int i = 0; i < 4; ++i) {
      store::RolloutPlan r;
      r.key = "gait " + std::to_string(i);
      r.ks = 0.4;
      r.kt = 0.8;
      r.source = "optimal";
      r.steps = settings.steps;
      r.p.assign(solved.p.data(), solved.p.data() + solved.p.size());
      r.w.assign(solved.w.data(), solved.w.data() + solved.w.size());
      r.log = i == 0;  // the report's Fig. 7: the worker sends this one's ZMP-tracking log
      plans.push_back(r);
    }
    store::Store s(db);
    ASSERT_EQ(s.planRollouts(config::rolloutSettingsHash(settings), config::rolloutToml(settings), plans, 0.0), 4);
  }
  InProcessCoordinator c(db, cfg);
  const pid_t victim = spawnWorker(c.endpoint, "victim");
  for (int i = 0; i < 500 && scalar(db, "SELECT COUNT(*) FROM task WHERE status = 'leased' AND kind = 'rollout' AND "
                                        "lease_owner = 'victim'") < 1; ++i)
    std::this_thread::sleep_for(20ms);
  ASSERT_EQ(scalar(db, "SELECT COUNT(*) FROM rollout"), 0) << "killed before it finished one";
  kill(victim, SIGKILL);
  waitpid(victim, nullptr, 0);
  const pid_t survivor = spawnWorker(c.endpoint, "survivor");
  ASSERT_TRUE(c.waitComplete(120s));
  reap(survivor);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM task WHERE status != 'done'"), 0);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM rollout"), 4) << "one row per rollout task";
  EXPECT_EQ(scalar(db, "SELECT COUNT(DISTINCT task_id) FROM rollout"), 4);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM rollout WHERE worker_id = 'survivor' AND walked = 1 AND steps = 3"), 4);
  EXPECT_GE(scalar(db, "SELECT MAX(attempts) FROM task WHERE kind = 'rollout'"), 1) << "the victim's lease lapsed";
  EXPECT_EQ(scalar(db, "SELECT rollouts FROM rollout_summary WHERE source = 'optimal'"), 4);
  // One log, every 2 ms of the 3 steps of 0.8 s: 1200 rows of 3 float64.
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM rollout_log"), 1);
  EXPECT_NEAR(scalar(db, "SELECT length(data) / 24 FROM rollout_log"), 1200, 2);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM rollout_log WHERE dt_s = 0.002 AND sole_heel_x < 0 AND sole_toe_x > 0"), 1);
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
  TestPeer fake(ctx, c.endpoint, "fake");
  ASSERT_TRUE(fake.handshake(1));
  const std::optional<wire::Envelope> a = fake.receive(wire::Envelope::kAssignment);
  ASSERT_TRUE(a);
  wire::Envelope bad = TestPeer::result(a->assignment().task_id(), a->assignment().lease_id(), std::nan(""));
  fake.send(bad);
  const std::optional<wire::Envelope> nan_ack = fake.receive(wire::Envelope::kAck);
  ASSERT_TRUE(nan_ack);
  EXPECT_FALSE(nan_ack->ack().accepted());
  EXPECT_NE(nan_ack->ack().reason().find("non-finite"), std::string::npos);
  // The rejected result ended its lease: the task comes again, under a new lease.
  fake.ready(1);
  const std::optional<wire::Envelope> again = fake.receive(wire::Envelope::kAssignment);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->assignment().task_id(), a->assignment().task_id());
  EXPECT_NE(again->assignment().lease_id(), a->assignment().lease_id());
  wire::Envelope short_p = TestPeer::result(again->assignment().task_id(), again->assignment().lease_id(), 1.0, 10);
  fake.send(short_p);
  const std::optional<wire::Envelope> size_ack = fake.receive(wire::Envelope::kAck);
  ASSERT_TRUE(size_ack);
  EXPECT_FALSE(size_ack->ack().accepted());
  EXPECT_NE(size_ack->ack().reason().find("expected 192"), std::string::npos);
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE rejected_reason IS NOT NULL AND p IS NULL"), 2);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM task WHERE status = 'done'"), 0);
  EXPECT_EQ(scalar(db, "SELECT attempts FROM task"), 2);
  EXPECT_EQ(c.coord.counters().results_rejected, 2);

  // A worker whose task threw says why: the reason reaches the Ack and the task, as printable
  // ASCII (control characters blanked, other bytes '?', so that no multi-byte character is
  // split by a cut and JSON output never sees invalid UTF-8).
  fake.ready(1);
  const std::optional<wire::Envelope> third = fake.receive(wire::Envelope::kAssignment);
  ASSERT_TRUE(third);
  std::string why = "[rollout.contact] model = \"x\":\nallowed: anchored, stribeck ";
  while (why.size() < 400) why += "\xce\xbc";  // μ across every cut
  wire::Envelope failed;
  failed.mutable_result()->set_task_id(third->assignment().task_id());
  failed.mutable_result()->set_lease_id(third->assignment().lease_id());
  failed.mutable_result()->set_solver_status("exception");
  failed.mutable_result()->set_error(why);
  fake.send(failed);
  const std::optional<wire::Envelope> failed_ack = fake.receive(wire::Envelope::kAck);
  ASSERT_TRUE(failed_ack) << "the Ack must still parse";
  EXPECT_FALSE(failed_ack->ack().accepted());
  const std::string reason = failed_ack->ack().reason();
  EXPECT_EQ(reason.rfind("the worker's task failed: [rollout.contact] model = \"x\": allowed: anchored, stribeck ??", 0), 0u)
      << reason;
  std::this_thread::sleep_for(100ms);
  const std::string stored = scalarText(db, "SELECT failure_reason FROM task");
  EXPECT_EQ(stored.rfind("rejected result: the worker's task failed: [rollout.contact]", 0), 0u) << stored;
  for (const char ch : reason + stored) EXPECT_LT(static_cast<unsigned char>(ch), 0x80) << reason << "\n" << stored;
  EXPECT_EQ(c.coord.counters().results_rejected, 3);
  EXPECT_EQ(scalarText(db, "SELECT status FROM task"), "failed") << "the third rejection was its last attempt";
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
  // Each point's best start was refined. The refine is the best unless it ends on a dearer
  // optimum than its start (adaptive collocation may add knots that the start never had).
  EXPECT_EQ(scalar(db, "SELECT COUNT(DISTINCT t.point_id) FROM result r JOIN task t ON t.id = r.task_id "
                       "WHERE t.kind = 'refine' AND r.counted = 1 AND r.converged = 1"), 2);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM best_per_point b WHERE b.kind = 'refine' OR b.cost < (SELECT MIN(r.cost) "
                       "FROM result r JOIN task t ON t.id = r.task_id WHERE t.point_id = b.point_id AND "
                       "t.kind = 'refine' AND r.counted = 1 AND r.converged = 1)"), 2);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE synthetic = 1"), 0);
  EXPECT_EQ(scalar(db, "SELECT MIN(length(p)) FROM result WHERE counted = 1"), 192 * 8);
}

// A task that fails for good is visible (exit code 4, status with its reason), and `retry`
// puts it back so that a resumed coordinator completes the sweep.
TEST_F(ServiceTest, AFailedTaskIsVisibleAndRetried) {
  const std::string config = writeConfig("solver = \"synthetic\"\nstarts_per_point = 1\nmax_attempts = 2", 2, 1);
  const std::string db = dir + "/s.db", endpoint = freeEndpoint();
  const pid_t coord = spawn({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", endpoint},
                            dir + "/coord.out");
  zmq::context_t ctx;
  TestPeer breaker(ctx, endpoint, "breaker");
  ASSERT_TRUE(breaker.handshake(1));
  std::uint64_t failed_task = 0;
  for (int attempt = 0; attempt < 2; ++attempt) {  // two invalid results: the task fails for good
    const std::optional<wire::Envelope> a = breaker.receive(wire::Envelope::kAssignment, 5.0);
    ASSERT_TRUE(a);
    failed_task = a->assignment().task_id();
    breaker.send(TestPeer::result(a->assignment().task_id(), a->assignment().lease_id(), std::nan("")));
    ASSERT_TRUE(breaker.receive(wire::Envelope::kAck, 5.0));
    if (attempt == 0) breaker.ready(1);
  }
  const pid_t w = spawnWorker(endpoint, "honest");
  EXPECT_EQ(exitCode(coord, 60), 4) << readFile(dir + "/coord.out");
  reap(w);
  EXPECT_NE(readFile(dir + "/coord.out").find("sweep incomplete"), std::string::npos);
  auto [code, out] = run({"gaitsweep", "status", "--db", db, "--json"});
  EXPECT_EQ(code, 0);
  EXPECT_NE(out.find("\"task_id\":" + std::to_string(failed_task)), std::string::npos) << out;
  EXPECT_NE(out.find("rejected result: non-finite cost"), std::string::npos) << out;
  EXPECT_NE(out.find("\"complete\":false"), std::string::npos) << out;
  std::tie(code, out) = run({"gaitsweep", "retry", "--db", db, "--task", std::to_string(failed_task)});
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("1 failed task(s) put back"), std::string::npos) << out;
  EXPECT_EQ(scalar(db, "SELECT attempts FROM task WHERE id = " + std::to_string(failed_task)), 0);
  const pid_t again = spawn({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", endpoint},
                            dir + "/again.out");
  const pid_t w2 = spawnWorker(endpoint, "honest2");
  EXPECT_EQ(exitCode(again, 60), 0) << readFile(dir + "/again.out");
  reap(w2);
  expectEveryTaskOnce(db);
}

}  // namespace
}  // namespace gaitsweep
