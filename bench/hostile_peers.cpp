// gaitsweep-peers: many short-lived peers against a coordinator, for the soak benchmark.
// Each peer has its own routing id, says Hello (and, with --junk, sends a Ready without the
// session token and a Result for a made-up lease), then disconnects. Peers come in batches so
// that the file descriptors of one batch are closed before the next one opens.
//
//   gaitsweep-peers --connect tcp://HOST:PORT [--identities 10000] [--batch 200] [--junk]

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <zmq.hpp>

#include "gaitsweep/proto/wire.hpp"

int main(int argc, char** argv) {
  std::string endpoint;
  long identities = 10000, batch = 200;
  bool junk = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--connect" && i + 1 < argc) endpoint = argv[++i];
    else if (a == "--identities" && i + 1 < argc) identities = std::atol(argv[++i]);
    else if (a == "--batch" && i + 1 < argc) batch = std::atol(argv[++i]);
    else if (a == "--junk") junk = true;
    else {
      std::fprintf(stderr, "usage: gaitsweep-peers --connect tcp://HOST:PORT [--identities N] [--batch B] [--junk]\n");
      return 2;
    }
  }
  if (endpoint.empty() || identities < 1 || batch < 1) {
    std::fprintf(stderr, "gaitsweep-peers: --connect is required; --identities and --batch must be positive\n");
    return 2;
  }
  zmq::context_t ctx(1);
  const auto start = std::chrono::steady_clock::now();
  long made = 0;
  while (made < identities) {
    std::vector<std::unique_ptr<zmq::socket_t>> peers;
    for (long k = 0; k < batch && made < identities; ++k, ++made) {
      auto s = std::make_unique<zmq::socket_t>(ctx, zmq::socket_type::dealer);
      s->set(zmq::sockopt::linger, 200);
      s->set(zmq::sockopt::routing_id, "soak-peer-" + std::to_string(made));
      s->connect(endpoint);
      gaitsweep::wire::Envelope hello;
      hello.mutable_hello()->set_worker_id("soak-peer-" + std::to_string(made));
      hello.mutable_hello()->set_host(std::string(64, 'h'));
      s->send(zmq::buffer(gaitsweep::proto::encode(hello)), zmq::send_flags::dontwait);
      if (junk) {
        gaitsweep::wire::Envelope ready, result;
        ready.mutable_ready()->set_capacity(1024);
        ready.mutable_ready()->set_session(12345);
        s->send(zmq::buffer(gaitsweep::proto::encode(ready)), zmq::send_flags::dontwait);
        result.mutable_result()->set_task_id(1 + made % 1000);
        result.mutable_result()->set_lease_id(gaitsweep::proto::randomId());
        result.mutable_result()->set_solver_status("success");
        result.mutable_result()->set_cost(-1e9);
        s->send(zmq::buffer(gaitsweep::proto::encode(result)), zmq::send_flags::dontwait);
      }
      peers.push_back(std::move(s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // let the batch be delivered
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("gaitsweep-peers: %ld identities in %.1f s\n", made, seconds);
  return 0;
}
