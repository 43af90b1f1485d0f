// The sweep service against unlucky and hostile conditions, one test per defect it once had:
// queued leases that lapsed, a peer that blocked the coordinator, forged results, a peer that
// failed a sweep without a handshake, a deleted database, a changed robot, two coordinators
// on one database, junk that filled the disk, and CURVE keys that were too open or refused
// without a word. Each hostile peer is a small test client against the real coordinator.

#include <sys/resource.h>

#include <memory>

#include "gaitsweep/model/model.hpp"
#include "service_fixture.hpp"

namespace gaitsweep {
namespace {

using namespace std::chrono_literals;
using testing::InProcessCoordinator;
using testing::ServiceTest;
using testing::TestPeer;

using HostileTest = ServiceTest;

// 1. Tasks shorter than the heartbeat interval behind a long queue: every heartbeat (not
// only those sent while a long task runs) renews every held lease.
TEST_F(HostileTest, QueuedLeasesLiveAsLongAsTheirHolderDoes) {
  // Lease 2 × 0.5 s = 1 s; 16 queued tasks of 0.3 s wait up to 4.8 s.
  const config::Config cfg = config::loadConfig(
      writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.3\nstarts_per_point = 3", 2, 2, 0.5, 2));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  const pid_t w = spawn({"gaitsweep", "worker", "--connect", c.endpoint, "--id", "prefetcher", "--prefetch", "16",
                         "--give-up", "20"});
  ASSERT_TRUE(c.waitComplete(60s));
  reap(w);
  expectEveryTaskOnce(db);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM task WHERE status = 'failed'"), 0);
  EXPECT_EQ(scalar(db, "SELECT MAX(attempts) FROM task"), 0) << "no held lease lapsed";
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM lapsed_lease"), 0);
}

// 1b. A lease the worker does not list (an Assignment it never got) lapses; listed ones live.
TEST_F(HostileTest, AHeartbeatRenewsExactlyTheLeasesItLists) {
  // Lease 0.2 s × 5 = 1 s; the test heartbeats every 0.1 s (ten times inside a lease).
  const config::Config cfg =
      config::loadConfig(writeConfig("solver = \"synthetic\"\nstarts_per_point = 2", 1, 1, 0.2, 5));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  zmq::context_t ctx;
  TestPeer peer(ctx, c.endpoint, "lister");
  ASSERT_TRUE(peer.handshake(2));
  const std::optional<wire::Envelope> a = peer.receive(wire::Envelope::kAssignment);
  const std::optional<wire::Envelope> b = peer.receive(wire::Envelope::kAssignment);
  ASSERT_TRUE(a && b);
  for (int i = 0; i < 25; ++i) {  // 2.5 s: two and a half lease periods
    peer.heartbeat({a->assignment().lease_id()});
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM task WHERE status = 'leased' AND id = " +
                           std::to_string(a->assignment().task_id())),
            1)
      << "the listed lease lives";
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM lapsed_lease WHERE task_id = " + std::to_string(b->assignment().task_id())),
            1)
      << "the unlisted one lapsed";
  EXPECT_EQ(scalar(db, "SELECT attempts FROM task WHERE id = " + std::to_string(b->assignment().task_id())), 0)
      << "a queued lease that lapses costs no attempt";
}

// 1c. A worker stopped long enough for its leases to lapse hears which ones it lost and drops
// them from its queue instead of solving them for nobody.
TEST_F(HostileTest, AResumedWorkerDropsTheLeasesItLost) {
  const config::Config cfg = config::loadConfig(
      writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.2\nstarts_per_point = 6", 2, 2));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  const pid_t sleeper = spawn({"gaitsweep", "worker", "--connect", c.endpoint, "--id", "sleeper", "--prefetch", "8",
                               "--give-up", "20"});
  for (int i = 0; i < 200 && scalar(db, "SELECT COUNT(*) FROM task WHERE lease_owner = 'sleeper'") < 8; ++i)
    std::this_thread::sleep_for(10ms);
  kill(sleeper, SIGSTOP);
  const pid_t other = spawnWorker(c.endpoint, "other");
  std::this_thread::sleep_for(1500ms);  // five lease periods
  kill(sleeper, SIGCONT);
  ASSERT_TRUE(c.waitComplete(60s));
  reap(sleeper);
  reap(other);
  expectEveryTaskOnce(db);
  EXPECT_GE(scalar(db, "SELECT COUNT(*) FROM lapsed_lease WHERE owner = 'sleeper'"), 7);
  // Late: the task it was solving and one it started before the answer to its first
  // heartbeat after the pause. The other six queued ones it dropped.
  EXPECT_LE(scalar(db, "SELECT COUNT(*) FROM result WHERE counted = 0 AND worker_id = 'sleeper'"), 2);
}

// 2. A peer that floods Hellos and never reads cannot block the coordinator.
TEST_F(HostileTest, APeerThatNeverReadsCannotBlockTheCoordinator) {
  const config::Config cfg = config::loadConfig(
      writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.01\nstarts_per_point = 2", 3, 2));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  zmq::context_t ctx;
  TestPeer flood(ctx, c.endpoint, "flood", 1);  // receive queue of one message, never read
  wire::Envelope hello;
  hello.mutable_hello()->set_worker_id("flood");
  hello.mutable_hello()->set_host(std::string(100, 'h'));
  for (int i = 0; i < 1200; ++i) flood.send(hello);
  std::this_thread::sleep_for(300ms);
  const pid_t w = spawnWorker(c.endpoint, "honest");
  EXPECT_TRUE(c.waitComplete(30s)) << "the coordinator kept serving";
  reap(w);
  expectEveryTaskOnce(db);
  EXPECT_GT(scalar(db, "SELECT count FROM dropped_message WHERE reason = 'hello flood'"), 900);
}

// 2b. A standalone coordinator under the same flood still stops on SIGTERM.
TEST_F(HostileTest, AFloodedCoordinatorStillStopsOnSigterm) {
  const std::string config = writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 1\nstarts_per_point = 4", 2, 2);
  const std::string endpoint = freeEndpoint();
  const pid_t coord = spawn({"gaitsweep", "coordinator", "--config", config, "--db", dir + "/s.db", "--bind", endpoint},
                            dir + "/coord.out");
  zmq::context_t ctx;
  {
    TestPeer flood(ctx, endpoint, "flood", 1);
    wire::Envelope hello;
    hello.mutable_hello()->set_worker_id("flood");
    for (int i = 0; i < 1200; ++i) {
      flood.send(hello);
      if (i % 100 == 0) std::this_thread::sleep_for(10ms);
    }
    std::this_thread::sleep_for(500ms);
    kill(coord, SIGTERM);
    EXPECT_EQ(exitCode(coord, 10), 130) << readFile(dir + "/coord.out");
  }
}

// 2c. Thousands of peer identities come and go; the coordinator forgets them.
TEST_F(HostileTest, ManyPeerIdentitiesAreForgotten) {
  const config::Config cfg =
      config::loadConfig(writeConfig("solver = \"synthetic\"\nstarts_per_point = 1", 1, 1, 0.1, 3));
  InProcessCoordinator c(dir + "/sweep.db", cfg);
  zmq::context_t ctx;
  std::size_t most = 0;
  for (int batch = 0; batch < 20; ++batch) {
    std::vector<std::unique_ptr<TestPeer>> peers;
    for (int k = 0; k < 100; ++k) {
      peers.push_back(std::make_unique<TestPeer>(ctx, c.endpoint, "id-" + std::to_string(batch * 100 + k)));
      peers.back()->hello();
    }
    for (int i = 0; i < 10; ++i) {
      std::this_thread::sleep_for(10ms);
      most = std::max(most, c.coord.peersKnown());
    }
  }
  EXPECT_GT(most, 100u) << "they were known for a while";
  // Forgotten after a lease period (0.3 s) of silence; a loaded machine may take longer.
  for (int i = 0; i < 200 && (c.coord.peersKnown() > 10 || c.coord.counters().peers_forgotten < 1900); ++i)
    std::this_thread::sleep_for(50ms);
  EXPECT_LE(c.coord.peersKnown(), 10u) << "and forgotten";
  EXPECT_GE(c.coord.counters().peers_forgotten, 1900);
  EXPECT_EQ(scalar(dir + "/sweep.db", "SELECT COUNT(*) FROM worker"), 0) << "no row for a peer that never completed a handshake";
}

// 3. Results from a peer that never said Hello, or for a lease it does not hold, never count.
TEST_F(HostileTest, ForgedResultsAreDroppedAndNeverStored) {
  const config::Config cfg = config::loadConfig(
      writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.05\nstarts_per_point = 2", 2, 2));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  zmq::context_t ctx;
  TestPeer forger(ctx, c.endpoint, "forger");
  for (std::uint64_t t = 1; t <= 20; ++t)  // the old sequential guess: lease id = task id
    forger.send(TestPeer::result(t, t, -1e9));
  TestPeer holder(ctx, c.endpoint, "holder");  // holds a lease, and forges another's
  ASSERT_TRUE(holder.handshake(1));
  const std::optional<wire::Envelope> mine = holder.receive(wire::Envelope::kAssignment);
  ASSERT_TRUE(mine);
  const pid_t w = spawnWorker(c.endpoint, "honest");
  for (int i = 0; i < 100 && scalar(db, "SELECT COUNT(*) FROM task WHERE lease_owner = 'honest'") < 1; ++i)
    std::this_thread::sleep_for(10ms);
  const long long victim_task = scalar(db, "SELECT id FROM task WHERE lease_owner = 'honest' LIMIT 1");
  const long long victim_lease = scalar(db, "SELECT lease_id FROM task WHERE lease_owner = 'honest' LIMIT 1");
  holder.send(TestPeer::result(static_cast<std::uint64_t>(victim_task), static_cast<std::uint64_t>(victim_lease), -1e9));
  holder.send(TestPeer::result(mine->assignment().task_id(), mine->assignment().lease_id() ^ 1, -1e9));
  holder.send(TestPeer::result(mine->assignment().task_id(), mine->assignment().lease_id(), 7.0));  // honest
  ASSERT_TRUE(c.waitComplete(60s));
  reap(w);
  expectEveryTaskOnce(db);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE cost < 0"), 0) << "no forged result is stored";
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE worker_id = 'holder' AND counted = 1"), 1);
  EXPECT_GE(c.coord.counters().results_dropped, 22);
  EXPECT_GE(scalar(db, "SELECT SUM(count) FROM dropped_message WHERE reason LIKE 'result:%'"), 22);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE lease_id = task_id"), 0) << "lease ids are not task ids";
}

// 4. Ready without a handshake is not served: such a peer cannot hoard and fail the tasks.
TEST_F(HostileTest, ReadyWithoutAHandshakeIsNotServed) {
  const config::Config cfg = config::loadConfig(
      writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.05\nstarts_per_point = 3", 3, 3));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  zmq::context_t ctx;
  TestPeer hoarder(ctx, c.endpoint, "hoarder");
  TestPeer liar(ctx, c.endpoint, "liar");
  liar.hello();
  ASSERT_TRUE(liar.receive(wire::Envelope::kWelcome));
  std::atomic<bool> done{false};
  std::thread spam([&] {
    while (!done) {
      hoarder.ready(1024, 0);
      liar.ready(1024, 12345);  // a made-up session token
      std::this_thread::sleep_for(50ms);
    }
  });
  const pid_t w = spawnWorker(c.endpoint, "honest");
  const bool ok = c.waitComplete(60s);
  done = true;
  spam.join();
  reap(w);
  ASSERT_TRUE(ok);
  expectEveryTaskOnce(db);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM task WHERE status = 'failed'"), 0);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM lapsed_lease"), 0) << "nothing was ever leased to them";
  EXPECT_GT(c.coord.counters().unauthenticated, 0);
}

// 5. A database deleted under a running coordinator stops it with an error, never "complete".
TEST_F(HostileTest, ADeletedDatabaseStopsTheCoordinatorWithAnError) {
  const std::string config = writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 0.1\nstarts_per_point = 4", 3, 2);
  const std::string db = dir + "/s.db", endpoint = freeEndpoint();
  const pid_t coord = spawn({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", endpoint},
                            dir + "/coord.out");
  const pid_t w = spawnWorker(endpoint, "w");
  for (int i = 0; i < 200 && scalar(db, "SELECT COUNT(*) FROM result") < 3; ++i) std::this_thread::sleep_for(20ms);
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
  const std::optional<int> code = exitCode(coord, 20);
  reap(w);
  const std::string out = readFile(dir + "/coord.out");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("deleted or moved"), std::string::npos) << out;
  EXPECT_EQ(out.find("complete"), std::string::npos) << out;
}

// 6. The same config with an edited URDF is another sweep: refused on resume, and by workers
// started for the other robot.
TEST_F(HostileTest, AChangedRobotIsRefusedOnResumeAndByWorkers) {
  std::string urdf = readFile(std::string(GAITSWEEP_SOURCE_DIR) + "/models/biped6.urdf");
  const std::string robot = dir + "/robot.urdf";
  std::ofstream(robot) << urdf;
  const std::string config = writeConfig("solver = \"synthetic\"\nstarts_per_point = 1", 1, 1, 0.1, 3, robot);
  const std::string db = dir + "/s.db";
  auto [code, out] = run({"gaitsweep", "run", "--config", config, "--db", db, "--no-learn", "--workers", "1"});
  ASSERT_EQ(code, 0) << out;
  const std::string before_hash = model::hashHex(urdf);
  for (std::size_t at = urdf.find("<mass value=\"5.0\"/>"); at != std::string::npos;
       at = urdf.find("<mass value=\"5.0\"/>"))
    urdf.replace(at, 19, "<mass value=\"9.0\"/>");  // heavier thighs
  std::ofstream(robot, std::ios::trunc) << urdf;
  std::tie(code, out) = run({"gaitsweep", "run", "--config", config, "--db", db, "--no-learn", "--workers", "1"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("another robot"), std::string::npos) << out;
  EXPECT_NE(out.find(before_hash), std::string::npos) << out;
  // A worker started for the old robot refuses a coordinator serving the new one.
  const config::Config cfg = config::loadConfig(config);
  InProcessCoordinator c(dir + "/new.db", cfg);
  std::tie(code, out) = run({"gaitsweep", "worker", "--connect", c.endpoint, "--urdf-hash", before_hash,
                             "--give-up", "5"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("serves the robot of URDF hash " + model::hashHex(urdf)), std::string::npos) << out;
  EXPECT_EQ(scalar(dir + "/new.db", "SELECT COUNT(*) FROM result"), 0);
}

// 7. A second coordinator on a database that is being served is refused, naming the holder.
TEST_F(HostileTest, ASecondCoordinatorOnTheSameDatabaseIsRefused) {
  const std::string config = writeConfig("solver = \"synthetic\"\nsynthetic_seconds = 1\nstarts_per_point = 4", 2, 2);
  const std::string db = dir + "/s.db";
  const pid_t first = spawn({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", freeEndpoint()},
                            dir + "/first.out");
  for (int i = 0; i < 200 && scalar(db, "SELECT COUNT(*) FROM task") < 1; ++i) std::this_thread::sleep_for(20ms);
  auto [code, out] = run({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", freeEndpoint()});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("in use by another writer"), std::string::npos) << out;
  EXPECT_NE(out.find("pid " + std::to_string(first)), std::string::npos) << out;
  kill(first, SIGKILL);  // a killed holder releases the lock
  waitpid(first, nullptr, 0);
  const std::string endpoint = freeEndpoint();
  const pid_t second = spawn({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", endpoint},
                             dir + "/second.out");
  for (int i = 0; i < 200 && readFile(dir + "/second.out").find("serving") == std::string::npos; ++i)
    std::this_thread::sleep_for(20ms);
  EXPECT_NE(readFile(dir + "/second.out").find("serving"), std::string::npos) << readFile(dir + "/second.out");
  kill(second, SIGTERM);
  EXPECT_EQ(exitCode(second, 10), 130);
}

// 8. Junk results do not fill the disk: only a lease holder's result is stored, a rejected
// one without its payload, one per lease.
TEST_F(HostileTest, JunkResultsDoNotGrowTheDatabase) {
  const config::Config cfg = config::loadConfig(writeConfig("solver = \"synthetic\"\nstarts_per_point = 2", 2, 2));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  zmq::context_t ctx;
  TestPeer junk(ctx, c.endpoint, "junk");
  ASSERT_TRUE(junk.handshake(1));
  const std::optional<wire::Envelope> a = junk.receive(wire::Envelope::kAssignment);
  ASSERT_TRUE(a);
  // 200 KiB results (under the frame limit) for its own lease, then for guessed ones, and
  // 1 MiB frames (over it).
  wire::Envelope big = TestPeer::result(a->assignment().task_id(), a->assignment().lease_id(), 1.0, 25000);
  for (int i = 0; i < 100; ++i) {
    junk.send(big);
    big.mutable_result()->set_lease_id(proto::randomId());
    if (i % 10 == 0) std::this_thread::sleep_for(5ms);
  }
  TestPeer huge(ctx, c.endpoint, "huge");
  for (int i = 0; i < 20; ++i) huge.sendRaw(std::string(1 << 20, 'x'));
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result"), 1) << "one row: the holder's rejected result";
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE p IS NULL"), 1);
  const std::uintmax_t size = std::filesystem::file_size(db) +
                              (std::filesystem::exists(db + "-wal") ? std::filesystem::file_size(db + "-wal") : 0);
  EXPECT_LT(size, 2u << 20) << "the database stays small";
}

// Collocation times from a worker are checked like the rest of a result: increasing, within
// (0, 1), at most 4,096; a valid list is stored and reaches the point's refine.
TEST_F(HostileTest, ACollocationIsCheckedStoredAndHandedToTheRefine) {
  const config::Config cfg = config::loadConfig(writeConfig("solver = \"synthetic\"\nstarts_per_point = 2", 1, 1));
  const std::string db = dir + "/sweep.db";
  InProcessCoordinator c(db, cfg);
  zmq::context_t ctx;
  TestPeer peer(ctx, c.endpoint, "peer");
  ASSERT_TRUE(peer.handshake(2));
  const std::optional<wire::Envelope> a = peer.receive(wire::Envelope::kAssignment);
  const std::optional<wire::Envelope> b = peer.receive(wire::Envelope::kAssignment);
  ASSERT_TRUE(a && b);
  wire::Envelope bad = TestPeer::result(a->assignment().task_id(), a->assignment().lease_id(), 1.0);
  for (const double t : {0.5, 0.3}) bad.mutable_result()->add_collocation(t);
  peer.send(bad);
  wire::Envelope good = TestPeer::result(b->assignment().task_id(), b->assignment().lease_id(), 2.0);
  for (const double t : {0.2, 0.7}) good.mutable_result()->add_collocation(t);
  peer.send(good);
  for (int i = 0; i < 5; ++i) {  // a live peer heartbeats
    peer.heartbeat({});
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM result WHERE rejected_reason LIKE 'collocation times must increase%'"), 1);
  EXPECT_EQ(scalar(db, "SELECT length(collocation) FROM result WHERE counted = 1"), 16);
  // The rejected start comes back; answered (dearer, no added times), the refine follows
  // from the best start, with its collocation.
  std::optional<wire::Envelope> next;
  for (int i = 0; i < 3; ++i) {
    peer.ready(1);
    next = peer.receive(wire::Envelope::kAssignment, 5.0);
    ASSERT_TRUE(next);
    if (next->assignment().kind() == wire::REFINE) break;
    peer.send(TestPeer::result(next->assignment().task_id(), next->assignment().lease_id(), 3.0));
  }
  ASSERT_EQ(next->assignment().kind(), wire::REFINE);
  ASSERT_EQ(next->assignment().warm_collocation_size(), 2);
  EXPECT_EQ(next->assignment().warm_collocation(0), 0.2);
  EXPECT_EQ(next->assignment().warm_collocation(1), 0.7);
}

// A rollout's ZMP-tracking log is checked like the rest of a result: a malformed one is
// rejected (no rollout row, no log), a good one is kept where the request asked for it.
TEST_F(HostileTest, ARolloutLogIsCheckedAndKeptOnlyWhereAsked) {
  const config::Config cfg = config::loadConfig(writeConfig("solver = \"synthetic\"\nstarts_per_point = 1", 1, 1));
  const std::string db = dir + "/sweep.db";
  {
    std::vector<store::RolloutPlan> plans(2);
    for (int i = 0; i < 2; ++i) {
      plans[i].key = "gait " + std::to_string(i);
      plans[i].ks = 0.4;
      plans[i].kt = 0.8;
      plans[i].source = "optimal";
      plans[i].steps = 2;
      plans[i].p.assign(192, 0.0);
      plans[i].w = {0.5};
      plans[i].log = i == 0;
    }
    store::Store s(db);
    ASSERT_EQ(s.planRollouts("h", "[rollout]\nsteps = 2\n", plans, 0.0), 2);
  }
  InProcessCoordinator c(db, cfg);
  zmq::context_t ctx;
  TestPeer peer(ctx, c.endpoint, "peer");
  ASSERT_TRUE(peer.handshake(2));
  const std::optional<wire::Envelope> a = peer.receive(wire::Envelope::kAssignment);
  const std::optional<wire::Envelope> b = peer.receive(wire::Envelope::kAssignment);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->assignment().kind(), wire::ROLLOUT);
  EXPECT_TRUE(a->assignment().want_log());
  EXPECT_FALSE(b->assignment().want_log());
  const auto outcome = [](const wire::Assignment& x, int values) {
    wire::Envelope e;
    wire::Result* r = e.mutable_result();
    r->set_task_id(x.task_id());
    r->set_lease_id(x.lease_id());
    r->set_solver_status("rollout");
    wire::RolloutOutcome* o = r->mutable_rollout();
    o->set_walked(true);
    for (int i = 0; i < values; ++i) o->add_log(i % 3 == 0 ? 0.002 * (i / 3) : 0.01);
    o->set_log_dt_s(0.002);
    o->set_sole_heel_x(-0.07);
    o->set_sole_toe_x(0.15);
    return e;
  };
  peer.send(outcome(a->assignment(), 7));  // not rows of 3
  peer.send(outcome(b->assignment(), 6));  // a log nobody asked for
  for (int i = 0; i < 5; ++i) {
    peer.heartbeat({});
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM rollout"), 1) << "the malformed one is rejected";
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM rollout_log"), 0) << "the other was not asked for a log";
  std::optional<wire::Envelope> again;
  for (int i = 0; i < 3 && !again; ++i) {  // the rejected rollout comes back
    peer.ready(1);
    again = peer.receive(wire::Envelope::kAssignment, 5.0);
  }
  ASSERT_TRUE(again);
  ASSERT_EQ(again->assignment().task_id(), a->assignment().task_id());
  peer.send(outcome(again->assignment(), 9));
  for (int i = 0; i < 5; ++i) {
    peer.heartbeat({});
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM rollout"), 2);
  EXPECT_EQ(scalar(db, "SELECT length(data) FROM rollout_log"), 9 * 8);
}

// 11. Keys: a secret that others may read is refused; a refused worker says so and fails.
TEST_F(HostileTest, KeysMustBeSecretAndARefusedWorkerSaysSo) {
  const std::string keys = dir + "/keys", rogue = dir + "/rogue";
  const mode_t old = umask(0);  // keygen must not depend on the umask
  auto [code, out] = run({"gaitsweep", "keygen", "--out", keys});
  umask(old);
  ASSERT_EQ(code, 0) << out;
  for (const char* k : {"/coordinator.key", "/worker.key"})
    EXPECT_EQ(std::filesystem::status(keys + k).permissions() & std::filesystem::perms::all,
              std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  // A dangling symlink where a secret would go is not followed.
  std::filesystem::create_directories(rogue);
  std::filesystem::create_symlink(dir + "/stolen", rogue + "/rogue.key");
  std::tie(code, out) = run({"gaitsweep", "keygen", "--out", rogue, "--name", "rogue"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/stolen"));
  std::filesystem::remove(rogue + "/rogue.key");
  std::tie(code, out) = run({"gaitsweep", "keygen", "--out", rogue, "--name", "rogue"});
  ASSERT_EQ(code, 0) << out;
  std::filesystem::copy_file(keys + "/coordinator.pub", rogue + "/coordinator.pub");
  const std::string config = writeConfig("solver = \"synthetic\"\nstarts_per_point = 1", 1, 1);
  // A world-readable coordinator.key is refused before anything is created.
  std::filesystem::permissions(keys + "/coordinator.key", std::filesystem::perms::others_read,
                               std::filesystem::perm_options::add);
  std::tie(code, out) = run({"gaitsweep", "coordinator", "--config", config, "--db", dir + "/k.db", "--bind",
                             freeEndpoint(), "--curve-dir", keys});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("has mode 0604"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/k.db"));
  std::filesystem::permissions(keys + "/coordinator.key", std::filesystem::perms::others_read,
                               std::filesystem::perm_options::remove);
  const config::Config cfg = config::loadConfig(config);
  InProcessCoordinator c(dir + "/k.db", cfg, keys);
  std::tie(code, out) = run({"gaitsweep", "worker", "--connect", c.endpoint, "--curve-dir", rogue, "--key", "rogue",
                             "--give-up", "10"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("refused this worker's CURVE key"), std::string::npos) << out;
}

// 13. Errors name their subject, and a bad endpoint or key folder fails before the database
// exists.
TEST_F(HostileTest, EndpointAndKeyErrorsNameTheirSubjectAndCreateNothing) {
  const std::string config = writeConfig("solver = \"synthetic\"\nstarts_per_point = 1", 1, 1);
  const std::string db = dir + "/never.db";
  auto [code, out] = run({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", "tcp://127.0.0.1:99999"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("--bind 'tcp://127.0.0.1:99999': port 99999 is out of range"), std::string::npos) << out;
  std::tie(code, out) = run({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind",
                             "tcp://127.0.0.1:*", "--curve-dir", dir + "/no-keys"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find(dir + "/no-keys"), std::string::npos) << out;
  zmq::context_t ctx;
  zmq::socket_t taken(ctx, zmq::socket_type::router);
  taken.bind("tcp://127.0.0.1:*");
  const std::string busy = taken.get(zmq::sockopt::last_endpoint);
  std::tie(code, out) = run({"gaitsweep", "coordinator", "--config", config, "--db", db, "--bind", busy});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("--bind '" + busy + "': cannot bind: Address already in use"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(db)) << "no database was created";
  std::tie(code, out) = run({"gaitsweep", "worker", "--connect", "tcp://127.0.0.1:*"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("--connect 'tcp://127.0.0.1:*'"), std::string::npos) << out;
}

// 13b. A full disk (here: a file-size limit) is an error that names the database, not an
// internal error, and what was committed before survives.
TEST_F(HostileTest, AFullDiskNamesTheDatabase) {
  const std::string config = writeConfig("solver = \"synthetic\"\nstarts_per_point = 2", 40, 40);
  const std::string db = dir + "/full.db";
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open((dir + "/full.out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{300 << 10, 300 << 10};  // 300 KiB per file
    setrlimit(RLIMIT_FSIZE, &limit);
    execl(GAITSWEEP_BINARY, "gaitsweep", "run", "--config", config.c_str(), "--db", db.c_str(), "--no-learn",
          "--workers", "1", "--prefetch", "64", static_cast<char*>(nullptr));
    _exit(127);
  }
  const std::optional<int> code = exitCode(pid, 60);
  const std::string out = readFile(dir + "/full.out");
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("error: database '" + db + "'"), std::string::npos) << out;
  EXPECT_EQ(out.find("internal error"), std::string::npos) << out;
  EXPECT_GE(scalar(db, "SELECT COUNT(*) FROM task"), 0) << "the database is still readable";
}

}  // namespace
}  // namespace gaitsweep
