#include "gaitsweep/worker/worker.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <cstdio>
#include <future>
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

namespace gaitsweep::worker {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// The problem definition received in Welcome, ready to solve.
struct Problem {
  config::Config config;
  std::unique_ptr<const config::Setup> setup;
  bool synthetic = false;
  double synthetic_seconds = 0.0;
};

std::unique_ptr<Problem> makeProblem(const wire::Welcome& w) {
  auto p = std::make_unique<Problem>();
  p->config = config::parseConfig(w.config_toml(), ".", "welcome");
  p->setup = config::makeSetup(p->config, &w.urdf_text());
  p->synthetic = w.solver() == "synthetic";
  p->synthetic_seconds = w.synthetic_seconds();
  return p;
}

/// A deterministic stand-in for Ipopt: marked `synthetic` in every result.
wire::Result syntheticSolve(const Problem& p, const wire::Assignment& a) {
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

wire::Result realSolve(const Problem& p, const wire::Assignment& a) {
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
    s = gait::refine(problem, x);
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
  for (int i = 0; i < s.z.size(); ++i) r.add_z(s.z[i]);
  return r;
}

class Session {
 public:
  Session(zmq::context_t& ctx, const WorkerOptions& o, const std::string& id) : socket_(ctx, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.set(zmq::sockopt::routing_id, id);
    socket_.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(proto::kMaxMessageBytes));
    if (!o.curve_dir.empty()) {
      socket_.set(zmq::sockopt::curve_serverkey, keys::readKey(o.curve_dir + "/coordinator.pub"));
      socket_.set(zmq::sockopt::curve_publickey, keys::readKey(o.curve_dir + "/" + o.curve_key + ".pub"));
      socket_.set(zmq::sockopt::curve_secretkey, keys::readKey(o.curve_dir + "/" + o.curve_key + ".key"));
    }
    socket_.connect(o.connect);
  }
  void send(const wire::Envelope& e) {
    const std::string bytes = proto::encode(e);
    socket_.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
  }
  /// Waits up to `seconds` for one valid envelope.
  std::optional<wire::Envelope> receive(double seconds) {
    zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, 1, std::chrono::milliseconds(static_cast<int>(seconds * 1000)));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;  // a signal: the caller checks its stop flag
      return std::nullopt;
    }
    if (!(items[0].revents & ZMQ_POLLIN)) return std::nullopt;
    zmq::message_t msg;
    if (!socket_.recv(msg, zmq::recv_flags::dontwait)) return std::nullopt;
    proto::Decoded d = proto::decode(msg.data(), msg.size());
    if (!d.ok()) {
      std::fprintf(stderr, "worker: dropped a %s message\n", proto::decodeErrorName(d.error));
      return std::nullopt;
    }
    return std::move(d.envelope);
  }

 private:
  zmq::socket_t socket_;
};

}  // namespace

int runWorker(const WorkerOptions& options, const std::atomic<bool>& stop) {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  const std::string id = options.id.empty() ? std::string(host) + ":" + std::to_string(getpid()) : options.id;
  zmq::context_t ctx(1);
  std::unique_ptr<Problem> problem;
  double backoff = options.reconnect_initial;
  int sent = 0;
  auto silent_since = Clock::now();
  while (!stop.load()) {
    Session session(ctx, options, id);
    wire::Envelope hello;
    wire::Hello* h = hello.mutable_hello();
    h->set_worker_id(id);
    h->set_host(host);
    h->set_pid(static_cast<unsigned>(getpid()));
    h->set_build_version("gaitsweep " GAITSWEEP_VERSION);
    session.send(hello);
    double interval = 1.0;
    int liveness = 3;
    auto last_heard = Clock::now();
    bool welcomed = false;
    bool shutdown = false;
    std::deque<wire::Assignment> queue;  // held leases, solved in order
    const auto ready = [&](int capacity) {
      wire::Envelope r;
      r.mutable_ready()->set_capacity(static_cast<unsigned>(capacity));
      session.send(r);
    };
    // Handles one message; returns false when it was not for the worker loop.
    const auto handle = [&](const wire::Envelope& e) {
      switch (e.body_case()) {
        case wire::Envelope::kWelcome:
          problem = makeProblem(e.welcome());
          interval = e.welcome().heartbeat_interval_ms() / 1000.0;
          liveness = static_cast<int>(e.welcome().liveness());
          welcomed = true;
          queue.clear();
          ready(std::max(1, options.prefetch));
          break;
        case wire::Envelope::kAssignment:
          if (problem) queue.push_back(e.assignment());
          break;
        case wire::Envelope::kShutdown:
          shutdown = true;
          break;
        default:  // heartbeats, acks
          break;
      }
    };
    while (!stop.load() && !shutdown) {
      if (!queue.empty()) {
        const wire::Assignment a = queue.front();
        queue.pop_front();
        // An instant synthetic task runs inline: there is nothing to heartbeat during it.
        const bool inline_task = problem->synthetic && problem->synthetic_seconds <= 0.0;
        std::future<wire::Result> job = std::async(
            inline_task ? std::launch::deferred : std::launch::async, [&problem, a] {
              return problem->synthetic ? syntheticSolve(*problem, a) : realSolve(*problem, a);
            });
        if (inline_task) job.wait();
        while (job.wait_for(std::chrono::duration<double>(interval)) != std::future_status::ready) {
          wire::Envelope beat;
          wire::Heartbeat* hb = beat.mutable_heartbeat();
          hb->set_task_id(a.task_id());
          hb->set_lease_id(a.lease_id());
          for (const wire::Assignment& held : queue) {
            hb->add_held_task_ids(held.task_id());
            hb->add_held_lease_ids(held.lease_id());
          }
          session.send(beat);
          while (std::optional<wire::Envelope> m = session.receive(0.0)) handle(*m);
          if (stop.load()) return sent;  // abandon: the leases expire on the coordinator
        }
        wire::Envelope out;
        try {
          *out.mutable_result() = job.get();
        } catch (const std::exception& ex) {
          out.mutable_result()->set_solver_status("exception");
          std::fprintf(stderr, "worker: task %llu failed: %s\n",
                       static_cast<unsigned long long>(a.task_id()), ex.what());
        }
        out.mutable_result()->set_task_id(a.task_id());
        out.mutable_result()->set_lease_id(a.lease_id());
        session.send(out);
        ++sent;
        last_heard = Clock::now();
        ready(1);
        continue;
      }
      std::optional<wire::Envelope> e = session.receive(welcomed ? interval : backoff);
      if (!e) {
        if (since(last_heard) > (welcomed ? interval * liveness : backoff)) break;  // reconnect
        continue;
      }
      last_heard = Clock::now();
      silent_since = last_heard;
      backoff = options.reconnect_initial;
      handle(*e);
      // Take everything else that is already there (prefetched assignments).
      while (std::optional<wire::Envelope> more = session.receive(0.0)) handle(*more);
    }
    if (shutdown) return sent;
    if (options.give_up_seconds > 0 && since(silent_since) > options.give_up_seconds) return sent;
    std::this_thread::sleep_for(std::chrono::duration<double>(backoff));
    backoff = std::min(options.reconnect_max, backoff * 2);
  }
  return sent;
}

}  // namespace gaitsweep::worker
