#include "gaitsweep/worker/worker.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <memory>
#include <optional>
#include <thread>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "gaitsweep/config/config.hpp"
#include "gaitsweep/config/setup.hpp"
#include "gaitsweep/gait/solver.hpp"
#include "gaitsweep/keys/keys.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/proto/wire.hpp"
#include "gaitsweep/sim/rollout.hpp"

namespace gaitsweep::worker {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// The problem definition received in Welcome, ready to solve.
struct Definition {
  config::Config config;
  std::unique_ptr<const config::Setup> setup;
  std::string config_hash, urdf_hash;
  bool synthetic = false;
  double synthetic_seconds = 0.0;
  /// An instant synthetic task runs inline: there is nothing to heartbeat during it.
  bool inline_tasks() const { return synthetic && synthetic_seconds <= 0.0; }
};

std::unique_ptr<Definition> makeDefinition(const wire::Welcome& w) {
  auto d = std::make_unique<Definition>();
  d->config = config::parseConfig(w.config_toml(), ".", "welcome");
  d->setup = config::makeSetup(d->config, &w.urdf_text());
  d->config_hash = w.problem_hash();
  d->urdf_hash = w.urdf_hash();
  d->synthetic = w.solver() == "synthetic";
  d->synthetic_seconds = w.synthetic_seconds();
  return d;
}

/// A deterministic stand-in for Ipopt: marked `synthetic` in every result.
wire::Result syntheticSolve(const Definition& p, const wire::Assignment& a) {
  if (p.synthetic_seconds > 0)
    std::this_thread::sleep_for(std::chrono::duration<double>(p.synthetic_seconds));
  wire::Result r;
  const double base = 1.0 + a.ks() * a.ks() + 1.0 / a.kt();
  const double jitter = static_cast<double>(a.seed() % 1000) * 1e-4;
  r.set_solver_status("success");
  r.set_cost(a.kind() == wire::REFINE ? base : base + jitter);
  r.set_iterations(1);
  r.set_synthetic(true);
  const int n = p.setup->trajectory.numParams();
  for (int i = 0; i < n; ++i) r.add_p(std::sin(0.1 * i + a.ks()) * a.kt());
  return r;
}

wire::Result realSolve(const Definition& p, const wire::Assignment& a) {
  const config::Setup& s0 = *p.setup;
  const gait::GaitProblem problem(s0.model, s0.trajectory, s0.cyclic, p.config.problem, {a.ks(), a.kt()},
                                  gait::parseCost(a.cost()));
  gait::SolveResult s;
  if (a.kind() == wire::REFINE) {
    const int np = s0.trajectory.numParams();
    if (a.warm_start_size() != np + problem.numW())
      throw std::invalid_argument("refine warm start has " + std::to_string(a.warm_start_size()) +
                                  " entries; expected " + std::to_string(np + problem.numW()));
    const Eigen::VectorXd pvec = Eigen::Map<const Eigen::VectorXd>(a.warm_start().data(), np);
    Eigen::VectorXd x(problem.numVariables());
    x << s0.cyclic.toZ(pvec),
        Eigen::Map<const Eigen::VectorXd>(a.warm_start().data() + np, problem.numW());
    s = gait::refine(problem, x, std::vector<double>(a.warm_collocation().begin(), a.warm_collocation().end()));
  } else {
    s = gait::solve(problem, p.config.start, a.seed());
  }
  wire::Result r;
  r.set_solver_status(gait::statusName(s.status));
  r.set_cost(s.score.cost);
  r.set_max_violation(s.score.max_violation);
  r.set_max_violation_dense(s.score.max_violation_dense);
  r.set_iterations(static_cast<unsigned>(s.iterations));
  r.set_seconds(s.seconds);
  for (int i = 0; i < s.p.size(); ++i) r.add_p(s.p[i]);
  for (int i = 0; i < s.w.size(); ++i) r.add_w(s.w[i]);
  for (const double t : s.collocation) r.add_collocation(t);
  return r;
}

/// The ZMP-tracking log of a rollout (the report's Fig. 7): planned ZMP and simulated CoP
/// relative to the stance foot, every 2 ms (at most proto::kMaxRolloutLogRows rows).
void addZmpLog(const model::Model& model, const sim::RolloutResult& out, wire::RolloutOutcome& o) {
  if (out.log.empty()) return;
  const double dt = out.log.size() > 1 ? out.log[1].t - out.log[0].t : 0.001;
  const std::size_t every = std::max<std::size_t>(
      {1, static_cast<std::size_t>(std::lround(0.002 / std::max(dt, 1e-6))),
       (out.log.size() + proto::kMaxRolloutLogRows - 1) / proto::kMaxRolloutLogRows});
  for (std::size_t i = 0; i < out.log.size(); i += every) {
    const sim::LogRow& row = out.log[i];
    o.add_log(row.t);
    o.add_log(row.zmp_plan - row.x0);
    o.add_log(row.cop_sim - row.x0);
  }
  o.set_log_dt_s(dt * static_cast<double>(every));
  o.set_sole_heel_x(model.sole.heel_x);
  o.set_sole_toe_x(model.sole.toe_x);
}

/// Walks the assignment's gait in Simbody with its settings (whatever the solver: a rollout
/// is a simulation, never synthetic).
wire::Result rolloutTask(const Definition& p, const wire::Assignment& a) {
  sim::RolloutOptions options = config::parseRolloutToml(a.rollout_settings(), "the assignment's rollout settings");
  if (a.steps() < 1 || a.steps() > 1000)
    throw std::invalid_argument("rollout steps " + std::to_string(a.steps()) + " outside [1, 1000]");
  options.steps = static_cast<int>(a.steps());
  const config::Setup& s0 = *p.setup;
  const gait::GaitProblem problem(s0.model, s0.trajectory, s0.cyclic, p.config.problem, {a.ks(), a.kt()},
                                  gait::parseCost(a.cost()));
  const Eigen::VectorXd pvec = Eigen::Map<const Eigen::VectorXd>(a.gait_p().data(), a.gait_p_size());
  const Eigen::VectorXd wvec = Eigen::Map<const Eigen::VectorXd>(a.gait_w().data(), a.gait_w_size());
  sim::RolloutRequest request;
  request.log = a.want_log();
  const sim::RolloutResult out = sim::rollout(s0.model, sim::planGait(problem, pvec, wvec), options, request);
  wire::Result r;
  r.set_solver_status("rollout");
  r.set_seconds(out.seconds);
  wire::RolloutOutcome* o = r.mutable_rollout();
  o->set_walked(out.walked);
  o->set_fell(out.fell);
  o->set_fell_at_s(out.fell_at_s);
  o->set_cause(sim::causeName(out.cause));
  const sim::RolloutMetrics& m = out.metrics;
  o->set_max_base_x_error(m.max_base_x_error);
  o->set_max_base_height_error(m.max_base_height_error);
  o->set_max_pitch_error(m.max_pitch_error);
  o->set_max_slip(m.max_slip);
  o->set_max_touchdown_error(m.max_touchdown_error);
  o->set_cop_rms(m.cop_rms);
  o->set_cop_max(m.cop_max);
  o->set_max_torque_ratio(m.max_torque_ratio);
  o->set_saturated_fraction(m.saturated_fraction);
  o->set_realtime_factor(m.realtime_factor);
  if (a.want_log()) addZmpLog(s0.model, out, *o);
  return r;
}

/// Solves (or walks) one assignment; a failure becomes a result with status "exception".
wire::Result solveTask(const Definition& p, const wire::Assignment& a) {
  wire::Result r;
  try {
    if (a.kind() == wire::ROLLOUT) r = rolloutTask(p, a);
    else r = p.synthetic ? syntheticSolve(p, a) : realSolve(p, a);
  } catch (const std::exception& ex) {
    r.Clear();
    r.set_solver_status(gait::statusName(gait::SolveStatus::kException));
    std::string why = ex.what();
    if (why.size() > 500) {  // at most 500 bytes, cut between UTF-8 characters (a string field must be UTF-8)
      std::size_t n = 500;
      while (n > 0 && (static_cast<unsigned char>(why[n]) & 0xC0) == 0x80) --n;
      why.resize(n);
    }
    r.set_error(why);
    std::fprintf(stderr, "worker: task %llu failed: %s\n", static_cast<unsigned long long>(a.task_id()), ex.what());
  }
  r.set_task_id(a.task_id());
  r.set_lease_id(a.lease_id());
  return r;
}

/// One task solved on its own thread; it says it has finished on an inproc PUSH socket, so
/// that the worker's poll wakes at once.
class Job {
 public:
  Job(zmq::context_t& ctx, const std::string& done_endpoint, std::shared_ptr<const Definition> def,
      wire::Assignment a)
      : assignment_(std::move(a)), def_(std::move(def)) {
    thread_ = std::thread([this, &ctx, done_endpoint] {
      result_ = solveTask(*def_, assignment_);
      zmq::socket_t done(ctx, zmq::socket_type::push);
      done.set(zmq::sockopt::linger, 1000);
      done.connect(done_endpoint);
      done.send(zmq::str_buffer("done"), zmq::send_flags::none);
    });
  }
  ~Job() {
    if (thread_.joinable()) thread_.join();
  }
  Job(const Job&) = delete;
  Job& operator=(const Job&) = delete;
  /// Waits for the thread (it has signalled) and returns its result.
  wire::Result take() {
    thread_.join();
    return std::move(result_);
  }
  const wire::Assignment& assignment() const { return assignment_; }
  bool discard = false;  //!< the sweep changed under it: its result is for nobody

 private:
  wire::Assignment assignment_;
  std::shared_ptr<const Definition> def_;
  wire::Result result_;
  std::thread thread_;
};

/// One connection to the coordinator: a DEALER with this worker's routing id, and a socket
/// monitor that reports a refused CURVE handshake.
class Session {
 public:
  Session(zmq::context_t& ctx, const WorkerOptions& o, const std::string& id, int serial)
      : socket_(ctx, zmq::socket_type::dealer), monitor_(ctx, zmq::socket_type::pair), endpoint_(o.connect) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.set(zmq::sockopt::routing_id, id);
    socket_.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(proto::kMaxMessageBytes));
    // Results, Readies and heartbeats of a fast worker must not meet a full queue (sends
    // do not block, so that silence is noticed; a dropped result would cost a lapsed lease).
    socket_.set(zmq::sockopt::sndhwm, 100000);
    socket_.set(zmq::sockopt::rcvhwm, 100000);
    if (!o.curve_dir.empty()) {
      key_ = o.curve_dir + "/" + o.curve_key + ".pub";
      socket_.set(zmq::sockopt::curve_serverkey, keys::readKey(o.curve_dir + "/coordinator.pub"));
      socket_.set(zmq::sockopt::curve_publickey, keys::readKey(key_));
      socket_.set(zmq::sockopt::curve_secretkey, keys::readSecretKey(o.curve_dir + "/" + o.curve_key + ".key"));
    }
    const std::string mon = "inproc://gaitsweep-worker-monitor-" + std::to_string(serial);
    if (zmq_socket_monitor(socket_.handle(), mon.c_str(),
                           ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL) != 0)
      throw std::runtime_error("worker: cannot monitor the socket");
    monitor_.connect(mon);
    socket_.connect(o.connect);
  }
  ~Session() { zmq_socket_monitor(socket_.handle(), nullptr, 0); }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  zmq::socket_t& socket() { return socket_; }
  zmq::socket_t& monitor() { return monitor_; }

  void send(const wire::Envelope& e) { sendBytes(proto::encode(e)); }
  void sendBytes(const std::string& bytes) {
    socket_.send(zmq::buffer(bytes), zmq::send_flags::dontwait);  // a full queue drops it: leases recover
  }

  /// The next valid envelope that is already there.
  std::optional<wire::Envelope> receive() {
    zmq::message_t msg;
    while (socket_.recv(msg, zmq::recv_flags::dontwait)) {
      proto::Decoded d = proto::decode(msg.data(), msg.size());
      if (d.ok()) return std::move(d.envelope);
      std::fprintf(stderr, "worker: dropped a %s message\n", proto::decodeErrorName(d.error));
    }
    return std::nullopt;
  }

  /// Throws when the monitor reports a failed handshake: a refused key or another mechanism.
  void checkHandshake() {
    std::vector<zmq::message_t> event;
    while (zmq::recv_multipart(monitor_, std::back_inserter(event), zmq::recv_flags::dontwait)) {
      if (event.size() >= 1 && event[0].size() >= 6) {
        std::uint16_t kind = 0;
        std::uint32_t value = 0;
        std::memcpy(&kind, event[0].data(), 2);
        std::memcpy(&value, static_cast<const char*>(event[0].data()) + 2, 4);
        if (kind == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
          throw std::invalid_argument("worker: the coordinator at " + endpoint_ + " refused this worker's CURVE key" +
                                      (key_.empty() ? std::string() : " '" + key_ + "'") + " (status " +
                                      std::to_string(value) + "): its public key is not among the allowed ones");
        if (kind == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL)
          throw std::invalid_argument("worker: the handshake with " + endpoint_ + " failed (ZMTP error 0x" +
                                      [&] {
                                        char b[12];
                                        std::snprintf(b, sizeof b, "%x", value);
                                        return std::string(b);
                                      }() +
                                      "): does the coordinator use CURVE (--curve-dir) when this worker does not, "
                                      "or the other way round?");
      }
      event.clear();
    }
  }

 private:
  zmq::socket_t socket_;
  zmq::socket_t monitor_;
  std::string endpoint_, key_;
};

class Worker {
 public:
  Worker(const WorkerOptions& o, const std::atomic<bool>& stop) : o_(o), stop_(stop) {
    char host[256] = {0};
    gethostname(host, sizeof host - 1);
    host_ = host;
    id_ = o.id.empty() ? host_ + ":" + std::to_string(getpid()) : o.id;
    done_endpoint_ = "inproc://gaitsweep-worker-done-" + std::to_string(reinterpret_cast<std::uintptr_t>(this));
    done_.bind(done_endpoint_);
  }

  WorkerReport run() {
    double backoff = o_.reconnect_initial;
    auto silent_since = Clock::now();
    int serial = 0;
    while (!stop_.load()) {
      Session s(ctx_, o_, id_, serial++);
      const Ending end = converse(s, backoff, silent_since);
      if (end == Ending::kShutdown) return {WorkerExit::kShutdown, sent_, shutdown_reason_};
      if (end == Ending::kStopped) break;
      if (o_.give_up_seconds > 0 && since(silent_since) > o_.give_up_seconds)
        return {WorkerExit::kGaveUp, sent_,
                "no coordinator answered at " + o_.connect + " for " + std::to_string(o_.give_up_seconds) + " s"};
      for (double slept = 0; slept < backoff && !stop_.load(); slept += 0.05)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      backoff = std::min(o_.reconnect_max, backoff * 2);
    }
    return {WorkerExit::kStopped, sent_, "stopped"};
  }

 private:
  enum class Ending { kShutdown, kStopped, kSilent };

  int held() const { return static_cast<int>(queue_.size()) + (job_ && !job_->discard ? 1 : 0); }

  void ready(Session& s, int capacity) {
    wire::Envelope r;
    r.mutable_ready()->set_capacity(static_cast<unsigned>(std::max(0, capacity)));
    r.mutable_ready()->set_session(session_);
    s.send(r);
  }

  void heartbeat(Session& s) {
    wire::Envelope beat;
    wire::Heartbeat* hb = beat.mutable_heartbeat();
    if (job_ && !job_->discard) hb->add_held_lease_ids(job_->assignment().lease_id());
    for (const wire::Assignment& a : queue_) hb->add_held_lease_ids(a.lease_id());
    s.send(beat);
  }

  /// A finished result: kept until acknowledged, sent now when the coordinator listens.
  void report(Session& s, wire::Result r) {
    wire::Envelope out;
    *out.mutable_result() = std::move(r);
    unacked_.push_back({out.result().lease_id(), proto::encode(out)});
    while (unacked_.size() > static_cast<std::size_t>(2 * o_.prefetch + 8)) unacked_.pop_front();
    ++sent_;
    if (welcomed_) {
      s.sendBytes(unacked_.back().second);
      ready(s, 1);
    }
  }

  void checkWelcome(const wire::Welcome& w) const {
    if (model::hashHex(w.urdf_text()) != w.urdf_hash() || model::problemHash(w.config_toml()) != w.problem_hash())
      throw std::invalid_argument("worker: the coordinator at " + o_.connect +
                                  " sent a Welcome whose hashes do not match its URDF and config texts");
    if (!o_.expect_config_hash.empty() && w.problem_hash() != o_.expect_config_hash)
      throw std::invalid_argument("worker: the coordinator at " + o_.connect + " serves the sweep of config hash " +
                                  w.problem_hash() + ", not " + o_.expect_config_hash +
                                  " as this worker was started for; it is another sweep");
    if (!o_.expect_urdf_hash.empty() && w.urdf_hash() != o_.expect_urdf_hash)
      throw std::invalid_argument("worker: the coordinator at " + o_.connect + " serves the robot of URDF hash " +
                                  w.urdf_hash() + ", not " + o_.expect_urdf_hash +
                                  " as this worker was started for; it is another sweep");
  }

  void onWelcome(Session& s, const wire::Welcome& w) {
    checkWelcome(w);
    const bool same = def_ && def_->config_hash == w.problem_hash() && def_->urdf_hash == w.urdf_hash() &&
                      def_->synthetic == (w.solver() == "synthetic");
    if (!same) {  // another sweep: what was held belongs to nobody now
      def_ = makeDefinition(w);
      queue_.clear();
      unacked_.clear();
      if (job_) job_->discard = true;
    }
    session_ = w.session();
    interval_ = std::max(0.001, w.heartbeat_interval_ms() / 1000.0);
    liveness_ = std::max(1, static_cast<int>(w.liveness()));
    welcomed_ = true;
    for (const auto& [lease, bytes] : unacked_) s.sendBytes(bytes);  // lost with a previous connection, maybe
    ready(s, o_.prefetch - held());
    if (held() > 0) heartbeat(s);  // at once: the answer names the held leases that lapsed meanwhile
  }

  /// Handles one message; true on Shutdown.
  bool handle(Session& s, const wire::Envelope& e) {
    switch (e.body_case()) {
      case wire::Envelope::kWelcome:
        onWelcome(s, e.welcome());
        return false;
      case wire::Envelope::kAssignment:
        if (welcomed_ && def_) queue_.push_back(e.assignment());
        return false;
      case wire::Envelope::kAck:
        for (auto it = unacked_.begin(); it != unacked_.end(); ++it)
          if (it->first == e.ack().lease_id()) {
            unacked_.erase(it);
            break;
          }
        return false;
      case wire::Envelope::kShutdown:
        shutdown_reason_ = e.shutdown().reason().substr(0, 200);
        return true;
      case wire::Envelope::kHeartbeat: {  // leases it listed that lapsed: nobody wants their results
        int dropped = 0;
        for (const std::uint64_t lost : e.heartbeat().lost_lease_ids())
          for (auto it = queue_.begin(); it != queue_.end(); ++it)
            if (it->lease_id() == lost) {
              queue_.erase(it);
              ++dropped;
              break;
            }
        if (dropped > 0 && welcomed_) ready(s, dropped);  // ask for as many live ones
        return false;
      }
      default:
        return false;
    }
  }

  /// Starts (or, for instant synthetic tasks, runs) the next queued task; true when it ran inline.
  bool startNext(Session& s) {
    if (!welcomed_ || job_ || queue_.empty() || !def_) return false;
    wire::Assignment a = std::move(queue_.front());
    queue_.pop_front();
    // Instant synthetic solves run inline, a burst of them (up to 1 ms) between two polls; a
    // rollout is a real simulation even then, on its own thread like a real solve.
    const auto instant = [&](const wire::Assignment& t) { return def_->inline_tasks() && t.kind() != wire::ROLLOUT; };
    if (instant(a)) {
      const auto until = Clock::now() + std::chrono::milliseconds(1);
      report(s, solveTask(*def_, a));
      while (!queue_.empty() && instant(queue_.front()) && Clock::now() < until) {
        report(s, solveTask(*def_, queue_.front()));
        queue_.pop_front();
      }
      return true;
    }
    job_ = std::make_unique<Job>(ctx_, done_endpoint_, def_, std::move(a));
    return false;
  }

  void finishJob(Session& s) {
    zmq::message_t m;
    while (done_.recv(m, zmq::recv_flags::dontwait)) {
    }
    if (!job_) return;
    wire::Result r = job_->take();
    const bool discard = job_->discard;
    job_.reset();
    if (!discard) report(s, std::move(r));
  }

  Ending converse(Session& s, double& backoff, Clock::time_point& silent_since) {
    wire::Envelope hello;
    wire::Hello* h = hello.mutable_hello();
    h->set_worker_id(id_);
    h->set_host(host_);
    h->set_pid(static_cast<unsigned>(getpid()));
    h->set_build_version("gaitsweep " GAITSWEEP_VERSION);
    s.send(hello);
    welcomed_ = false;
    auto last_heard = Clock::now();
    auto next_beat = Clock::now();
    auto last_turn = Clock::now();
    while (!stop_.load()) {
      // A turn of this loop never waits longer than a heartbeat interval. A longer gap means
      // this process was stopped or starved (SIGSTOP, a paused VM): its leases have probably
      // lapsed and the coordinator has forgotten this session, while the heartbeats queued
      // before the pause would make it look alive. Say hello again: the answer to the first
      // heartbeat then names the leases it lost.
      if (welcomed_ && since(last_turn) > interval_ * liveness_) return Ending::kSilent;
      last_turn = Clock::now();
      const bool ran_inline = startNext(s);
      // Heartbeats go out every interval while welcomed, and also while reconnecting with leases
      // held: their ids renew them even at a restarted coordinator that does not know us yet.
      const bool beating = welcomed_ || held() > 0;
      if (beating && Clock::now() >= next_beat) {
        heartbeat(s);
        next_beat = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(interval_));
      }
      const double to_beat = std::chrono::duration<double>(next_beat - Clock::now()).count();
      double wait = welcomed_ ? to_beat : beating ? std::min(backoff, to_beat) : backoff;
      if (ran_inline || (welcomed_ && !job_ && !queue_.empty())) wait = 0.0;
      zmq::pollitem_t items[] = {{s.socket().handle(), 0, ZMQ_POLLIN, 0},
                                 {done_.handle(), 0, ZMQ_POLLIN, 0},
                                 {s.monitor().handle(), 0, ZMQ_POLLIN, 0}};
      try {
        zmq::poll(items, 3, std::chrono::milliseconds(static_cast<long>(std::max(0.0, wait) * 1000)));
      } catch (const zmq::error_t& e) {
        if (e.num() != EINTR) throw;  // a signal: the loop checks its stop flag
        continue;
      }
      if (items[2].revents & ZMQ_POLLIN) s.checkHandshake();
      if (items[1].revents & ZMQ_POLLIN) finishJob(s);
      if (items[0].revents & ZMQ_POLLIN) {
        while (std::optional<wire::Envelope> e = s.receive()) {
          // The session lives while the coordinator heartbeats it (it does so only for peers it
          // knows): an Ack alone may come from a coordinator that has forgotten this session.
          const wire::Envelope::BodyCase kind = e->body_case();
          if (kind == wire::Envelope::kHeartbeat || kind == wire::Envelope::kWelcome ||
              kind == wire::Envelope::kAssignment)
            last_heard = Clock::now();
          silent_since = Clock::now();
          if (handle(s, *e)) return Ending::kShutdown;
          if (welcomed_) backoff = o_.reconnect_initial;
        }
      }
      if (since(last_heard) > (welcomed_ ? interval_ * liveness_ : backoff)) return Ending::kSilent;
    }
    return Ending::kStopped;
  }

  const WorkerOptions& o_;
  const std::atomic<bool>& stop_;
  std::string id_, host_;
  zmq::context_t ctx_{1};
  zmq::socket_t done_{ctx_, zmq::socket_type::pull};
  std::string done_endpoint_;
  // What survives a reconnection:
  std::shared_ptr<const Definition> def_;
  std::deque<wire::Assignment> queue_;   // held leases, solved in the order received
  std::unique_ptr<Job> job_;             // the task being solved
  std::deque<std::pair<std::uint64_t, std::string>> unacked_;  // results not yet acknowledged (bounded), by lease
  int sent_ = 0;
  std::string shutdown_reason_;
  // Of the current connection:
  std::uint64_t session_ = 0;
  bool welcomed_ = false;
  double interval_ = 1.0;
  int liveness_ = 3;
};

}  // namespace

WorkerReport runWorker(const WorkerOptions& options, const std::atomic<bool>& stop) {
  if (options.prefetch < 1) throw std::invalid_argument("worker: prefetch must be at least 1");
  proto::checkEndpoint(options.connect, false, "--connect");
  Worker w(options, stop);
  return w.run();
}

}  // namespace gaitsweep::worker
