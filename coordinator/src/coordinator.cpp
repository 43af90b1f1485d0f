#include "gaitsweep/coordinator/coordinator.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include <set>
#include <thread>

#include "gaitsweep/gait/global_search.hpp"
#include "gaitsweep/keys/keys.hpp"
#include "gaitsweep/model/model.hpp"
#include "gaitsweep/proto/wire.hpp"

namespace gaitsweep::coordinator {

std::pair<std::string, std::string> generateKeyPair() {
  char pub[41] = {0}, sec[41] = {0};
  if (zmq_curve_keypair(pub, sec) != 0)
    throw std::runtime_error("CURVE is not available in this libzmq");
  return {pub, sec};
}

CoordinatorOptions optionsFrom(const config::Config& config, const std::string& bind,
                               const std::string& curve_dir) {
  CoordinatorOptions o;
  o.bind = bind;
  o.heartbeat_seconds = config.sweep.heartbeat_seconds;
  o.liveness = config.sweep.liveness;
  o.max_attempts = config.sweep.max_attempts;
  o.curve_dir = curve_dir;
  return o;
}

double now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

namespace {

std::string hex(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

bool finite(const google::protobuf::RepeatedField<double>& v) {
  for (const double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

struct Coordinator::Impl {
  store::Store& store;
  config::Config config;
  CoordinatorOptions options;
  std::int64_t sweep_id = 0;
  std::string urdf_text, urdf_hash, problem_hash;
  int n_spline = 0;
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::router};
  struct Peer {
    double last_seen = 0.0;
    int want = 0;  // tasks the peer asked for and has not received
  };
  std::map<std::string, Peer> peers;  // by ZeroMQ routing id
  /// Messages queued while a store transaction is open; sent after its commit, so that no
  /// acknowledgement or assignment leaves before the state it reports is durable.
  std::vector<std::pair<std::string, std::string>> outbox;
  bool batching = false;

  // ZAP (ZeroMQ authentication): a REP socket on inproc://zeromq.zap.01 of this context
  // that admits CURVE clients whose public key is allowed.
  std::set<std::string> allowed;  // Z85 public keys
  std::thread zap;
  std::atomic<bool> zap_stop{false};
  std::atomic<long> refused{0};

  Impl(store::Store& s, const config::Config& c, CoordinatorOptions o)
      : store(s), config(c), options(o) {}
  ~Impl() {
    zap_stop = true;
    if (zap.joinable()) zap.join();
  }

  void startZap() {
    zmq::socket_t rep(context, zmq::socket_type::rep);
    rep.set(zmq::sockopt::linger, 0);
    rep.bind("inproc://zeromq.zap.01");
    zap = std::thread([this, sock = std::move(rep)]() mutable {
      while (!zap_stop) {
        zmq::pollitem_t items[] = {{sock.handle(), 0, ZMQ_POLLIN, 0}};
        try {
          zmq::poll(items, 1, std::chrono::milliseconds(100));
        } catch (const zmq::error_t&) {
          continue;  // interrupted by a signal
        }
        if (!(items[0].revents & ZMQ_POLLIN)) continue;
        std::vector<zmq::message_t> req;
        try {
          if (!zmq::recv_multipart(sock, std::back_inserter(req))) continue;
        } catch (const zmq::error_t&) {
          continue;
        }
        // version, request id, domain, address, identity, mechanism, credentials...
        bool ok = false;
        if (req.size() >= 7 && req[5].to_string() == "CURVE" && req[6].size() == 32) {
          char z85[41] = {0};
          zmq_z85_encode(z85, static_cast<const uint8_t*>(req[6].data()), 32);
          ok = allowed.count(z85) > 0;
        }
        if (!ok) ++refused;
        const std::string id = req.size() > 1 ? req[1].to_string() : "";
        sock.send(zmq::str_buffer("1.0"), zmq::send_flags::sndmore);
        sock.send(zmq::buffer(id), zmq::send_flags::sndmore);
        sock.send(zmq::buffer(std::string(ok ? "200" : "400")), zmq::send_flags::sndmore);
        sock.send(zmq::buffer(std::string(ok ? "OK" : "key not allowed")), zmq::send_flags::sndmore);
        sock.send(zmq::str_buffer(""), zmq::send_flags::sndmore);
        sock.send(zmq::str_buffer(""), zmq::send_flags::none);
      }
    });
  }

  void send(const std::string& to, const wire::Envelope& e) {
    if (batching) {
      outbox.emplace_back(to, proto::encode(e));
      return;
    }
    sendBytes(to, proto::encode(e));
  }

  void flush() {
    for (const auto& [to, bytes] : outbox) sendBytes(to, bytes);
    outbox.clear();
  }

  void sendBytes(const std::string& to, const std::string& bytes) {
    try {
      socket.send(zmq::buffer(to), zmq::send_flags::sndmore);
      socket.send(zmq::buffer(bytes), zmq::send_flags::none);
    } catch (const zmq::error_t&) {
      peers.erase(to);  // ROUTER_MANDATORY: the peer is gone
    }
  }

  double leaseSeconds() const { return options.heartbeat_seconds * options.liveness; }

  /// Hands a task to an idle peer; false when none is pending.
  bool assign(const std::string& to) {
    const double t = now();
    const std::optional<store::Lease> lease = store.leaseNext(to, t, t + leaseSeconds());
    if (!lease) return false;
    wire::Envelope e;
    wire::Assignment* a = e.mutable_assignment();
    a->set_task_id(lease->task_id);
    a->set_lease_id(lease->lease_id);
    a->set_kind(lease->kind == store::TaskKind::kRefine ? wire::REFINE : wire::OPTIMIZE);
    a->set_ks(lease->ks);
    a->set_kt(lease->kt);
    a->set_seed(lease->seed);
    a->set_cost(gait::costName(config.sweep.cost));
    for (const double v : lease->warm_p) a->add_warm_start(v);
    for (const double v : lease->warm_w) a->add_warm_start(v);
    --peers[to].want;
    send(to, e);
    return true;
  }

  std::string validate(const wire::Result& r) const {
    if (!std::isfinite(r.cost()) || !std::isfinite(r.max_violation()) ||
        !std::isfinite(r.max_violation_dense()) || !std::isfinite(r.seconds()))
      return "non-finite cost, violation or time";
    if (r.p_size() != n_spline)
      return "p has " + std::to_string(r.p_size()) + " entries; expected " + std::to_string(n_spline);
    if (!finite(r.p()) || !finite(r.w())) return "non-finite p or w";
    return "";
  }

  void onMessage(const std::string& from, const wire::Envelope& e, Counters& counters) {
    const double t = now();
    Peer& peer = peers[from];
    peer.last_seen = t;
    switch (e.body_case()) {
      case wire::Envelope::kHello: {
        const wire::Hello& h = e.hello();
        store.touchWorker(h.worker_id().empty() ? from : h.worker_id(), h.host(),
                          static_cast<int>(h.pid()), h.build_version(), t);
        wire::Envelope w;
        wire::Welcome* welcome = w.mutable_welcome();
        welcome->set_urdf_text(urdf_text);
        welcome->set_config_toml(config.text);
        welcome->set_urdf_hash(urdf_hash);
        welcome->set_problem_hash(problem_hash);
        welcome->set_solver(config.sweep.solver);
        welcome->set_synthetic_seconds(config.sweep.synthetic_seconds);
        welcome->set_heartbeat_interval_ms(static_cast<unsigned>(options.heartbeat_seconds * 1000));
        welcome->set_liveness(static_cast<unsigned>(options.liveness));
        send(from, w);
        break;
      }
      case wire::Envelope::kReady:
        peer.want += std::max(1u, std::min(e.ready().capacity(), 1024u));
        while (peer.want > 0 && assign(from)) {
        }
        if (peer.want > 0 && store.complete()) sendShutdown(from, "sweep complete");
        break;
      case wire::Envelope::kHeartbeat: {
        const wire::Heartbeat& h = e.heartbeat();
        store.workerSeen(from, t);  // `status` counts workers alive by last_seen
        if (h.task_id() != 0)
          store.renewLease(static_cast<std::int64_t>(h.task_id()),
                           static_cast<std::int64_t>(h.lease_id()), t + leaseSeconds());
        for (int i = 0; i < std::min(h.held_task_ids_size(), h.held_lease_ids_size()); ++i)
          store.renewLease(static_cast<std::int64_t>(h.held_task_ids(i)),
                           static_cast<std::int64_t>(h.held_lease_ids(i)), t + leaseSeconds());
        break;
      }
      case wire::Envelope::kResult: {
        const wire::Result& r = e.result();
        store::ResultRecord rec;
        rec.task_id = static_cast<std::int64_t>(r.task_id());
        rec.lease_id = static_cast<std::int64_t>(r.lease_id());
        rec.worker_id = from;
        rec.solver_status = r.solver_status();
        rec.cost = r.cost();
        rec.max_violation = r.max_violation();
        rec.max_violation_dense = r.max_violation_dense();
        rec.iterations = static_cast<int>(r.iterations());
        rec.seconds = r.seconds();
        rec.p.assign(r.p().begin(), r.p().end());
        rec.w.assign(r.w().begin(), r.w().end());
        rec.synthetic = r.synthetic();
        const std::string reason = validate(r);
        const store::Intake intake = store.recordResult(rec, t, reason);  // committed here
        counters.results_counted += intake == store::Intake::kCounted;
        counters.results_stale += intake == store::Intake::kStale;
        counters.results_rejected += intake == store::Intake::kRejected;
        wire::Envelope ack;
        ack.mutable_ack()->set_task_id(r.task_id());
        ack.mutable_ack()->set_lease_id(r.lease_id());
        ack.mutable_ack()->set_accepted(intake == store::Intake::kCounted);
        ack.mutable_ack()->set_reason(intake == store::Intake::kRejected ? reason
                                      : intake == store::Intake::kStale ? "stale lease"
                                                                        : "");
        send(from, ack);
        break;
      }
      default:  // a coordinator-bound peer must not send Welcome, Assignment, ...
        ++counters.dropped;
        std::fprintf(stderr, "coordinator: dropped an out-of-protocol message from a peer\n");
    }
  }

  void sendShutdown(const std::string& to, const std::string& reason) {
    wire::Envelope e;
    e.mutable_shutdown()->set_reason(reason);
    send(to, e);
  }
};

Coordinator::Coordinator(store::Store& store, const config::Config& config,
                         CoordinatorOptions options)
    : impl_(new Impl(store, config, options)) {
  Impl& m = *impl_;
  const model::Model robot = model::loadModel(config.robot.urdf, config.robot.gravity);
  m.urdf_text = robot.urdf_text;
  m.urdf_hash = hex(robot.urdf_hash);
  m.problem_hash = hex(model::fnv1a64(config.text));
  m.n_spline = model::kNumJoints * config.spline.control_points;
  m.sweep_id = store.openSweep(config.text, m.problem_hash, gait::costName(config.sweep.cost),
                               config.sweep.solver, now());
  store.recordRobot(m.sweep_id, m.urdf_text);
  std::vector<store::PlannedPoint> points;
  std::uint64_t index = 0;
  for (const double ks : config.grid.ks.values())
    for (const double kt : config.grid.kt.values()) {
      store::PlannedPoint p{ks, kt, {}};
      for (int k = 0; k < config.sweep.starts_per_point; ++k)
        p.seeds.push_back(gait::startSeed(config.sweep.seed, index, k) & 0x7fffffffffffffffull);
      points.push_back(std::move(p));
      ++index;
    }
  store.planTasks(m.sweep_id, points);
}

Coordinator::~Coordinator() { delete impl_; }

std::string Coordinator::bind() {
  Impl& m = *impl_;
  m.socket.set(zmq::sockopt::linger, 0);
  m.socket.set(zmq::sockopt::router_mandatory, 1);
  // A worker that reconnects under its id takes its routing over from the dead connection.
  m.socket.set(zmq::sockopt::router_handover, 1);
  m.socket.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(proto::kMaxMessageBytes));
  if (!m.options.curve_dir.empty()) {
    const std::string secret = keys::readKey(m.options.curve_dir + "/coordinator.key");
    for (const std::string& k : keys::publicKeys(m.options.curve_dir, "coordinator")) m.allowed.insert(k);
    if (m.allowed.empty())
      throw std::invalid_argument("CURVE folder '" + m.options.curve_dir +
                                  "' has no worker public key (*.pub besides coordinator.pub)");
    m.startZap();
    m.socket.set(zmq::sockopt::curve_server, 1);
    m.socket.set(zmq::sockopt::curve_secretkey, secret);
    m.socket.set(zmq::sockopt::zap_domain, std::string("gaitsweep"));
  }
  m.socket.bind(m.options.bind);
  return m.socket.get(zmq::sockopt::last_endpoint);
}

bool Coordinator::serve(const std::atomic<bool>& stop,
                        const std::function<void(const store::Progress&)>& progress) {
  Impl& m = *impl_;
  double last_beat = 0.0, last_expiry = 0.0;
  while (!stop.load()) {
    counters_.handshakes_refused = m.refused.load();
    zmq::pollitem_t items[] = {{m.socket.handle(), 0, ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, 1, std::chrono::milliseconds(static_cast<int>(m.options.heartbeat_seconds * 250)));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;  // a signal: the loop checks `stop`
      continue;
    }
    // Drain everything that arrived in one transaction (batched commits); replies wait in
    // the outbox until the commit, so results are committed before they are acknowledged.
    m.store.begin();
    m.batching = true;
    for (int drained = 0; (items[0].revents & ZMQ_POLLIN) && drained < 10000; ++drained) {
      std::vector<zmq::message_t> parts;
      const auto n = zmq::recv_multipart(m.socket, std::back_inserter(parts), zmq::recv_flags::dontwait);
      if (!n) break;
      ++counters_.messages;
      if (parts.size() != 2) {
        ++counters_.dropped;
        std::fprintf(stderr, "coordinator: dropped a frame with %zu parts\n", parts.size());
        continue;
      }
      const std::string from = parts[0].to_string();
      const proto::Decoded d = proto::decode(parts[1].data(), parts[1].size());
      if (!d.ok()) {
        ++counters_.dropped;
        std::fprintf(stderr, "coordinator: dropped a %s message (%zu bytes)\n",
                     proto::decodeErrorName(d.error), parts[1].size());
        continue;
      }
      m.onMessage(from, d.envelope, counters_);
    }
    const double t = now();
    // Lease expiry is checked a few times per heartbeat, not on every drained batch.
    if (t - last_expiry >= 0.25 * m.options.heartbeat_seconds) {
      last_expiry = t;
      m.store.expireLeases(t, m.options.max_attempts);
    }
    std::vector<std::string> waiting;
    for (const auto& [id, peer] : m.peers)
      if (peer.want > 0) waiting.push_back(id);
    for (const std::string& id : waiting)
      while (m.peers.count(id) && m.peers[id].want > 0 && m.assign(id)) {
      }
    m.store.commit();
    m.batching = false;
    m.flush();
    if (t - last_beat >= m.options.heartbeat_seconds) {
      last_beat = t;
      wire::Envelope beat;
      beat.mutable_heartbeat();
      std::vector<std::string> ids;
      for (const auto& [id, peer] : m.peers) ids.push_back(id);
      for (const std::string& id : ids) m.send(id, beat);
      if (progress) progress(m.store.progress());
    }
    if (m.store.complete()) {
      m.store.markComplete(m.sweep_id, t);
      std::vector<std::string> ids;
      for (const auto& [id, peer] : m.peers) ids.push_back(id);
      for (const std::string& id : ids) m.sendShutdown(id, "sweep complete");
      if (progress) progress(m.store.progress());
      return true;
    }
  }
  return false;
}

}  // namespace gaitsweep::coordinator
