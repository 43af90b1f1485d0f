#include "gaitsweep/coordinator/coordinator.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "gaitsweep/gait/global_search.hpp"
#include "gaitsweep/gait/solver.hpp"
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

const char* outcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kComplete: return "complete";
    case Outcome::kIncomplete: return "incomplete";
    case Outcome::kStopped: return "stopped";
  }
  return "?";
}

namespace {

bool finite(const google::protobuf::RepeatedField<double>& v) {
  for (const double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

/// A routing id as text: as it is when printable, else 0x + hex (ZeroMQ's own ids are binary).
std::string peerName(const std::string& routing_id) {
  bool printable = !routing_id.empty();
  for (const unsigned char c : routing_id) printable = printable && c > 0x20 && c < 0x7f;
  if (printable) return routing_id;
  static const char* const kHex = "0123456789abcdef";
  std::string out = "0x";
  for (const unsigned char c : routing_id) out += {kHex[c >> 4], kHex[c & 15]};
  return out;
}

constexpr int kMaxCollocation = 4096;  // added collocation times in one result

bool knownStatus(const std::string& s) {
  for (int i = 0; i <= static_cast<int>(gait::SolveStatus::kInternalError); ++i)
    if (s == gait::statusName(static_cast<gait::SolveStatus>(i))) return true;
  return false;
}

}  // namespace

struct Coordinator::Impl {
  config::Config config;
  CoordinatorOptions options;
  Counters& counters;
  std::string endpoint, urdf_text, urdf_hash, problem_hash;
  bool shutdown_when_complete = true;  //!< false while another stage will need the workers
  double last_beat = 0.0, last_expiry = 0.0;
  /// One turn of the serving loop: wait up to timeout_ms for messages, take them (in one
  /// batch), expire leases and heartbeat when due. False when a signal interrupted the wait.
  bool step(store::Store& store, int timeout_ms, const std::function<void(const store::Progress&)>& progress);
  int n_spline = 0;
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::router};

  struct Peer {
    std::string name;             // routing id as text: the owner of its leases
    std::uint64_t session = 0;    // the token of its last Welcome
    bool established = false;     // sent Ready with that token
    double last_seen = 0.0;
    double welcomed_at = -1e300;  // Welcomes are rate-limited (one per heartbeat interval)
    int want = 0;                 // tasks it asked for and has not received
    std::string host, version;    // from its Hello (bounded), for the worker table
    int pid = 0;
  };
  std::unordered_map<std::string, Peer> peers;  // by routing id
  std::unordered_map<std::string, int> held;    // current leases per owner name
  std::map<std::string, std::pair<long long, std::string>> drops;  // since the last flush: reason → (n, last peer)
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

  Impl(const config::Config& c, CoordinatorOptions o, Counters& k) : config(c), options(std::move(o)), counters(k) {}
  ~Impl() {
    zap_stop = true;
    if (zap.joinable()) zap.join();
  }

  double leaseSeconds() const { return options.heartbeat_seconds * options.liveness; }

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

  void bindSocket() {
    proto::checkEndpoint(options.bind, true, "--bind");
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::router_mandatory, 1);
    // A worker that reconnects under its id takes its routing over from the dead connection.
    socket.set(zmq::sockopt::router_handover, 1);
    socket.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(proto::kMaxInboundBytes));
    // What may wait for one peer: its assignments (at most max_held), their acks, heartbeats
    // and rate-limited Welcomes. The default of 1,000 dropped assignments in bursts of short
    // tasks (each then waited for its lease to lapse).
    socket.set(zmq::sockopt::sndhwm, 4 * options.max_held + 1000);
    socket.set(zmq::sockopt::rcvhwm, 4 * options.max_held + 1000);
    if (!options.curve_dir.empty()) {
      const std::string secret = keys::readSecretKey(options.curve_dir + "/coordinator.key");
      for (const std::string& k : keys::publicKeys(options.curve_dir, "coordinator")) allowed.insert(k);
      if (allowed.empty())
        throw std::invalid_argument("CURVE folder '" + options.curve_dir +
                                    "' has no worker public key (*.pub besides coordinator.pub)");
      startZap();
      socket.set(zmq::sockopt::curve_server, 1);
      socket.set(zmq::sockopt::curve_secretkey, secret);
      socket.set(zmq::sockopt::zap_domain, std::string("gaitsweep"));
    }
    try {
      socket.bind(options.bind);
    } catch (const zmq::error_t& e) {
      throw std::invalid_argument("--bind '" + options.bind + "': cannot bind: " + e.what());
    }
    endpoint = socket.get(zmq::sockopt::last_endpoint);
  }

  void drop(const std::string& reason, const std::string& from) {
    auto& [n, last] = drops[reason];
    ++n;
    last = peerName(from);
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

  /// Never blocks: a peer whose queue is full misses the message (its leases recover it);
  /// a peer that is gone is forgotten.
  void sendBytes(const std::string& to, const std::string& bytes) {
    try {
      if (!socket.send(zmq::buffer(to), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
        ++counters.sends_dropped;
        return;
      }
      socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
    } catch (const zmq::error_t&) {
      peers.erase(to);  // ROUTER_MANDATORY: EHOSTUNREACH, the peer is gone
    }
  }

  /// Hands one task to an established peer; false when none is pending.
  bool assign(store::Store& store, const std::string& to, Peer& peer) {
    const double t = store::now();
    const std::optional<store::Lease> lease =
        store.leaseNext(peer.name, t, t + leaseSeconds(), proto::randomId());
    if (!lease) return false;
    wire::Envelope e;
    wire::Assignment* a = e.mutable_assignment();
    a->set_task_id(static_cast<std::uint64_t>(lease->task_id));
    a->set_lease_id(lease->lease_id);
    a->set_kind(lease->kind == store::TaskKind::kRefine    ? wire::REFINE
                : lease->kind == store::TaskKind::kRollout ? wire::ROLLOUT
                                                           : wire::OPTIMIZE);
    a->set_ks(lease->ks);
    a->set_kt(lease->kt);
    a->set_seed(lease->seed);
    a->set_cost(gait::costName(config.sweep.cost));
    for (const double v : lease->warm_p) a->add_warm_start(v);
    for (const double v : lease->warm_w) a->add_warm_start(v);
    for (const double v : lease->warm_collocation) a->add_warm_collocation(v);
    if (lease->kind == store::TaskKind::kRollout) {
      for (const double v : lease->gait_p) a->add_gait_p(v);
      for (const double v : lease->gait_w) a->add_gait_w(v);
      a->set_steps(static_cast<unsigned>(std::max(0, lease->steps)));
      a->set_rollout_settings(lease->settings_toml);
      a->set_want_log(lease->want_log);
    }
    --peer.want;
    ++held[peer.name];
    send(to, e);
    return true;
  }

  void serveWaiting(store::Store& store) {
    for (auto& [id, peer] : peers)
      while (peer.established && peer.want > 0 && assign(store, id, peer)) {
      }
  }

  /// A rollout's outcome: finite, non-negative metrics and a known cause.
  static std::string validateRollout(const wire::Result& r) {
    const wire::RolloutOutcome& o = r.rollout();
    if (r.solver_status() != "rollout") return "a rollout outcome with solver status '" + r.solver_status().substr(0, 32) + "'";
    if (r.p_size() != 0 || r.w_size() != 0 || r.collocation_size() != 0) return "a rollout outcome with a solve's payload";
    const double values[] = {o.fell_at_s(), o.max_base_x_error(), o.max_base_height_error(), o.max_pitch_error(),
                             o.max_slip(), o.max_touchdown_error(), o.cop_rms(), o.cop_max(),
                             o.max_torque_ratio(), o.saturated_fraction(), o.realtime_factor(), r.seconds()};
    for (const double v : values)
      if (!std::isfinite(v) || v < 0.0) return "a rollout metric that is negative or not finite";
    if (o.saturated_fraction() > 1.0) return "a saturated fraction above 1";
    static const char* const causes[] = {"", "pitch", "height", "contact", "slip", "touchdown"};
    bool known = false;
    for (const char* c : causes) known = known || o.cause() == c;
    if (!known) return "unknown rollout cause";
    if (o.walked() && (o.fell() || !o.cause().empty())) return "a rollout that walked with a cause";
    if (!o.walked() && o.cause().empty()) return "a rollout that did not walk without a cause";
    if (o.log_size() > 0) {
      if (o.log_size() % proto::kRolloutLogWidth != 0 || o.log_size() > proto::kRolloutLogWidth * proto::kMaxRolloutLogRows)
        return "a rollout log of " + std::to_string(o.log_size()) + " values (rows of " +
               std::to_string(proto::kRolloutLogWidth) + ", at most " + std::to_string(proto::kMaxRolloutLogRows) + ")";
      if (!(o.log_dt_s() > 0.0 && o.log_dt_s() <= 1.0) || !std::isfinite(o.sole_heel_x()) ||
          !std::isfinite(o.sole_toe_x()) || !(o.sole_heel_x() < o.sole_toe_x()))
        return "a rollout log with a bad time step or sole";
      for (int i = 0; i < o.log_size(); i += proto::kRolloutLogWidth)
        if (!std::isfinite(o.log(i)) || std::isinf(o.log(i + 1)) || std::isinf(o.log(i + 2)))
          return "a rollout log with a non-finite time or an infinite position";
    }
    return "";
  }

  std::string validate(const wire::Result& r) const {
    if (r.solver_status() == "exception") {  // the worker's own account, printable ASCII only
      std::string why = r.error().substr(0, 300);
      for (char& ch : why) {
        const auto b = static_cast<unsigned char>(ch);
        if (b < 0x20 || b == 0x7f) ch = ' ';
        else if (b >= 0x80) ch = '?';  // no split characters, control or bidi codes from a peer
      }
      return "the worker's task failed: " + (why.empty() ? std::string("no reason given") : why);
    }
    if (r.has_rollout()) return validateRollout(r);
    if (!knownStatus(r.solver_status())) return "unknown solver status";
    if (!std::isfinite(r.cost()) || !std::isfinite(r.max_violation()) ||
        !std::isfinite(r.max_violation_dense()) || !std::isfinite(r.seconds()))
      return "non-finite cost, violation or time";
    if (r.p_size() != n_spline)
      return "p has " + std::to_string(r.p_size()) + " entries; expected " + std::to_string(n_spline);
    if (r.w_size() > 64) return "w has " + std::to_string(r.w_size()) + " entries; at most 64 are allowed";
    if (!finite(r.p()) || !finite(r.w())) return "non-finite p or w";
    if (r.collocation_size() > kMaxCollocation)
      return "collocation has " + std::to_string(r.collocation_size()) + " times; at most " +
             std::to_string(kMaxCollocation) + " are allowed";
    for (int i = 0; i < r.collocation_size(); ++i)
      if (!(r.collocation(i) > 0.0 && r.collocation(i) < 1.0) || (i > 0 && !(r.collocation(i) > r.collocation(i - 1))))
        return "collocation times must increase within (0, 1)";
    return "";
  }

  void onHello(const std::string& from, const wire::Hello& h, double t) {
    auto it = peers.find(from);
    if (it == peers.end()) {
      if (peers.size() >= options.max_peers) return drop("peer table full", from);
      it = peers.emplace(from, Peer{}).first;
      it->second.name = peerName(from);
    }
    Peer& peer = it->second;
    peer.last_seen = t;
    if (t - peer.welcomed_at < options.heartbeat_seconds) return drop("hello flood", from);
    peer.welcomed_at = t;
    peer.host = h.host().substr(0, 100);
    peer.version = h.build_version().substr(0, 100);
    peer.pid = static_cast<int>(std::min<std::uint32_t>(h.pid(), INT32_MAX));
    peer.session = proto::randomId();
    peer.established = false;
    peer.want = 0;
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
    welcome->set_session(peer.session);
    send(from, w);
  }

  void onReady(store::Store& store, const std::string& from, const wire::Ready& r, double t) {
    const auto it = peers.find(from);
    if (it == peers.end() || it->second.session == 0 || r.session() != it->second.session) {
      ++counters.unauthenticated;
      return drop("ready without handshake", from);
    }
    Peer& peer = it->second;
    peer.last_seen = t;
    if (!peer.established) {
      peer.established = true;
      store.touchWorker(peer.name, peer.host, peer.pid, peer.version, t);
    }
    const auto h = held.find(peer.name);
    const int room = options.max_held - (h == held.end() ? 0 : h->second) - peer.want;
    peer.want += std::max(0, std::min(static_cast<int>(std::min(r.capacity(), 1024u)), room));
    while (peer.want > 0 && assign(store, from, peer)) {
    }
  }

  void onHeartbeat(store::Store& store, const std::string& from, const wire::Heartbeat& h, double t) {
    // The lease ids authorize the renewal (a restarted coordinator takes the heartbeats of
    // its predecessor's workers before they say hello again).
    const std::string name = peerName(from);
    const int n = std::min(h.held_lease_ids_size(), options.max_held);
    const auto it = peers.find(from);
    if (n > 0) {
      std::vector<std::uint64_t> ids(h.held_lease_ids().begin(), h.held_lease_ids().begin() + n);
      const std::vector<std::uint64_t> lost = store.renewLeases(name, ids, t + leaseSeconds());
      if (!lost.empty() && it != peers.end() && it->second.established) {  // spare it work for nobody
        wire::Envelope e;
        for (const std::uint64_t l : lost) e.mutable_heartbeat()->add_lost_lease_ids(l);
        send(from, e);
      }
    }
    if (it != peers.end() && it->second.established) {
      it->second.last_seen = t;
      store.workerSeen(name, t);
    }
  }

  void onResult(store::Store& store, const std::string& from, const wire::Result& r, double t) {
    store::ResultRecord rec;
    rec.task_id = static_cast<std::int64_t>(std::min<std::uint64_t>(r.task_id(), INT64_MAX));
    rec.lease_id = r.lease_id();
    rec.worker_id = peerName(from);
    rec.solver_status = r.solver_status();
    rec.cost = r.cost();
    rec.max_violation = r.max_violation();
    rec.max_violation_dense = r.max_violation_dense();
    rec.iterations = static_cast<int>(std::min<std::uint32_t>(r.iterations(), INT32_MAX));
    rec.seconds = r.seconds();
    rec.synthetic = r.synthetic();
    const std::string reason = validate(r);
    if (reason.empty()) {
      rec.p.assign(r.p().begin(), r.p().end());
      rec.w.assign(r.w().begin(), r.w().end());
      rec.collocation.assign(r.collocation().begin(), r.collocation().end());
      if (r.has_rollout()) {
        const wire::RolloutOutcome& o = r.rollout();
        store::RolloutRecord out;
        out.walked = o.walked();
        if (o.fell()) out.fell_at_s = o.fell_at_s();
        out.cause = o.cause();
        out.max_base_x_error = o.max_base_x_error();
        out.max_base_height_error = o.max_base_height_error();
        out.max_pitch_error = o.max_pitch_error();
        out.max_slip = o.max_slip();
        out.max_touchdown_error = o.max_touchdown_error();
        out.cop_rms = o.cop_rms();
        out.cop_max = o.cop_max();
        out.max_torque_ratio = o.max_torque_ratio();
        out.saturated_fraction = o.saturated_fraction();
        out.realtime_factor = o.realtime_factor();
        out.log.assign(o.log().begin(), o.log().end());
        out.log_dt_s = o.log_dt_s();
        out.sole_heel_x = o.sole_heel_x();
        out.sole_toe_x = o.sole_toe_x();
        rec.rollout = out;
      }
    }
    const store::IntakeOutcome intake = store.recordResult(rec, t, reason, options.max_attempts);
    const auto it = peers.find(from);
    if (it != peers.end()) it->second.last_seen = t;
    switch (intake.intake) {
      case store::Intake::kCounted: ++counters.results_counted; break;
      case store::Intake::kStale: ++counters.results_stale; break;
      case store::Intake::kRejected: ++counters.results_rejected; break;
      case store::Intake::kDropped:
        ++counters.results_dropped;
        return drop("result: " + intake.reason, from);  // no reply: nothing to tell a non-holder
    }
    if (intake.intake == store::Intake::kCounted || intake.intake == store::Intake::kRejected) {
      auto h = held.find(rec.worker_id);
      if (h != held.end() && --h->second <= 0) held.erase(h);
    }
    wire::Envelope ack;
    ack.mutable_ack()->set_task_id(r.task_id());
    ack.mutable_ack()->set_lease_id(r.lease_id());
    ack.mutable_ack()->set_accepted(intake.intake == store::Intake::kCounted);
    ack.mutable_ack()->set_reason(intake.reason);
    send(from, ack);
  }

  void onMessage(store::Store& store, const std::string& from, const wire::Envelope& e) {
    const double t = store::now();
    switch (e.body_case()) {
      case wire::Envelope::kHello: return onHello(from, e.hello(), t);
      case wire::Envelope::kReady: return onReady(store, from, e.ready(), t);
      case wire::Envelope::kHeartbeat: return onHeartbeat(store, from, e.heartbeat(), t);
      case wire::Envelope::kResult: return onResult(store, from, e.result(), t);
      default:  // a coordinator-bound peer must not send Welcome, Assignment, ...
        ++counters.dropped;
        return drop("out of protocol", from);
    }
  }

  /// Takes up to a batch of frames that are waiting.
  void drain(store::Store& store, bool readable) {
    for (int drained = 0; readable && drained < 10000; ++drained) {
      std::vector<zmq::message_t> parts;
      const auto n = zmq::recv_multipart(socket, std::back_inserter(parts), zmq::recv_flags::dontwait);
      if (!n) break;
      ++counters.messages;
      const std::string from = parts.empty() ? "" : parts[0].to_string();
      if (parts.size() != 2) {
        ++counters.dropped;
        drop("frame with " + std::to_string(std::min<std::size_t>(parts.size(), 9)) + " parts", from);
        continue;
      }
      const proto::Decoded d = proto::decode(parts[1].data(), parts[1].size(), proto::kMaxInboundBytes);
      if (!d.ok()) {
        ++counters.dropped;
        drop(std::string("frame ") + proto::decodeErrorName(d.error), from);
        continue;
      }
      onMessage(store, from, d.envelope);
    }
  }

  void expire(store::Store& store, double t) {
    for (const store::Lapsed& l : store.expireLeases(t, options.max_attempts)) {
      auto h = held.find(l.owner);
      if (h != held.end() && --h->second <= 0) held.erase(h);
    }
  }

  /// Once per heartbeat: the dropped summary into the store (and one log line), and silent
  /// peers forgotten.
  void housekeeping(store::Store& store, double t) {
    if (!drops.empty()) {
      std::string line;
      for (const auto& [reason, v] : drops) {
        store.addDropped(reason, v.first, v.second, t);
        line += (line.empty() ? "" : ", ") + reason + " x" + std::to_string(v.first);
      }
      std::fprintf(stderr, "coordinator: dropped %s\n", line.c_str());
      drops.clear();
    }
    for (auto it = peers.begin(); it != peers.end();) {
      if (t - it->second.last_seen > leaseSeconds()) {
        it = peers.erase(it);
        ++counters.peers_forgotten;
      } else {
        ++it;
      }
    }
  }

  void heartbeatPeers() {
    wire::Envelope beat;
    beat.mutable_heartbeat();
    const std::string bytes = proto::encode(beat);
    std::vector<std::string> ids;
    for (const auto& [id, peer] : peers)
      if (peer.established) ids.push_back(id);
    for (const std::string& id : ids) sendBytes(id, bytes);
  }

  void shutdownPeers(const std::string& reason) {
    wire::Envelope e;
    e.mutable_shutdown()->set_reason(reason);
    const std::string bytes = proto::encode(e);
    std::vector<std::string> ids;
    for (const auto& [id, peer] : peers) ids.push_back(id);
    for (const std::string& id : ids) sendBytes(id, bytes);
  }

  /// One poll's worth of work in one transaction: replies wait in the outbox until the
  /// commit; a failure rolls back the whole batch and sends none of them.
  void batch(store::Store& store, bool readable, bool expiry_due, bool beat_due, double t) {
    store.begin();
    batching = true;
    try {
      drain(store, readable);
      if (expiry_due) expire(store, t);
      serveWaiting(store);
      if (beat_due) housekeeping(store, t);
      batching = false;
      store.commit();
      counters.peers_known = static_cast<long>(peers.size());
    } catch (...) {
      batching = false;
      outbox.clear();
      store.rollback();
      throw;
    }
    flush();
  }

  void openSweep(store::Store& store, double t) {
    store::SweepIdentity id;
    id.config_text = config.text;
    id.config_hash = problem_hash;
    id.urdf_text = urdf_text;
    id.urdf_hash = urdf_hash;
    id.cost = gait::costName(config.sweep.cost);
    id.solver = config.sweep.solver;
    const std::int64_t sweep_id = store.openSweep(id, t);
    std::vector<store::PlannedPoint> points;
    std::uint64_t index = 0;
    for (const double ks : config.grid.ks.values())
      for (const double kt : config.grid.kt.values()) {
        points.push_back({ks, kt, gait::pointSeeds(config.sweep.seed, index, config.sweep.starts_per_point)});
        ++index;
      }
    store.planTasks(sweep_id, points);
    // Results from before collocations were recorded count only where they meet the bound.
    if (std::isfinite(config.problem.dense_tol)) store.requireDense(config.problem.dense_tol);
    // The workers of a previous coordinator get one more lease period to come back.
    store.extendLeases(t + 2 * leaseSeconds());
    held.clear();
    for (const auto& [owner, n] : store.leasesByOwner()) held[owner] = n;
  }
};

Coordinator::Coordinator(const config::Config& config, CoordinatorOptions options)
    : impl_(std::make_unique<Impl>(config, std::move(options), counters_)) {
  Impl& m = *impl_;
  if (!(m.options.heartbeat_seconds > 0) || m.options.liveness < 1 || m.options.max_attempts < 1 ||
      m.options.max_held < 1)
    throw std::invalid_argument("coordinator: heartbeat, liveness, max_attempts and max_held must be positive");
  const model::Model robot = m.options.urdf_text.empty() ? model::loadModel(config.robot.urdf, config.robot.gravity)
                                                         : model::parseModel(m.options.urdf_text, config.robot.gravity);
  m.urdf_text = robot.urdf_text;
  m.urdf_hash = model::hashHex(robot.urdf_text);
  m.problem_hash = model::problemHash(config.text);
  m.n_spline = model::kNumJoints * config.spline.control_points;
  m.bindSocket();
}

Coordinator::~Coordinator() = default;

const std::string& Coordinator::endpoint() const { return impl_->endpoint; }
const std::string& Coordinator::configHash() const { return impl_->problem_hash; }
const std::string& Coordinator::urdfHash() const { return impl_->urdf_hash; }
void Coordinator::setShutdownWhenComplete(bool shutdown) { impl_->shutdown_when_complete = shutdown; }

bool Coordinator::Impl::step(store::Store& store, int timeout_ms,
                             const std::function<void(const store::Progress&)>& progress) {
  counters.handshakes_refused = refused.load();
  zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0}};
  try {
    zmq::poll(items, 1, std::chrono::milliseconds(timeout_ms));
  } catch (const zmq::error_t& e) {
    if (e.num() != EINTR) throw;  // a signal: the caller checks its stop flag
    return false;
  }
  const double t = store::now();
  // Lease expiry is checked a few times per heartbeat, not on every drained batch.
  const bool expiry_due = t - last_expiry >= 0.25 * options.heartbeat_seconds;
  const bool beat_due = t - last_beat >= options.heartbeat_seconds;
  if (expiry_due) last_expiry = t;
  batch(store, (items[0].revents & ZMQ_POLLIN) != 0, expiry_due, beat_due, t);
  if (beat_due) {
    last_beat = t;
    store.checkFile();
    heartbeatPeers();
    if (progress) progress(store.progress());
  }
  return true;
}

Outcome Coordinator::serve(store::Store& store, const std::atomic<bool>& stop,
                           const std::function<void(const store::Progress&)>& progress) {
  Impl& m = *impl_;
  m.openSweep(store, store::now());
  while (!stop.load()) {
    if (!m.step(store, static_cast<int>(m.options.heartbeat_seconds * 250), progress)) continue;
    if (store.complete()) {
      store.checkFile();
      const store::Progress p = store.progress();
      const bool failures = p.tasks_failed + p.rollouts_failed > 0;
      store.markComplete(store.sweep()->id, store::now());
      if (m.shutdown_when_complete) m.shutdownPeers(failures ? "sweep finished with failed tasks" : "sweep complete");
      if (progress) progress(store.progress());
      return failures ? Outcome::kIncomplete : Outcome::kComplete;
    }
  }
  return Outcome::kStopped;
}

void Coordinator::pump(store::Store& store) {
  Impl& m = *impl_;
  if (store::now() - m.last_beat < 0.5 * m.options.heartbeat_seconds) return;  // often enough for liveness
  m.step(store, 0, {});
}

}  // namespace gaitsweep::coordinator
