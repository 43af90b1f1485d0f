#include "gaitsweep/proto/wire.hpp"

#include <sys/random.h>

#include <cerrno>
#include <cstring>
#include <iterator>
#include <mutex>
#include <stdexcept>

namespace gaitsweep::proto {

const char* decodeErrorName(DecodeError error) {
  switch (error) {
    case DecodeError::kOk: return "ok";
    case DecodeError::kTooLarge: return "too_large";
    case DecodeError::kMalformed: return "malformed";
    case DecodeError::kWrongVersion: return "wrong_version";
    case DecodeError::kEmptyBody: return "empty_body";
  }
  return "malformed";
}

Decoded decode(const void* data, std::size_t size, std::size_t max_bytes) {
  Decoded d;
  if (size > max_bytes) {
    d.error = DecodeError::kTooLarge;
    return d;
  }
  if (!d.envelope.ParseFromArray(data, static_cast<int>(size))) {
    d.error = DecodeError::kMalformed;
    return d;
  }
  if (d.envelope.protocol_version() != kProtocolVersion) {
    d.error = DecodeError::kWrongVersion;
    return d;
  }
  if (d.envelope.body_case() == wire::Envelope::BODY_NOT_SET) d.error = DecodeError::kEmptyBody;
  return d;
}

std::string encode(wire::Envelope envelope) {
  envelope.set_protocol_version(kProtocolVersion);
  return envelope.SerializeAsString();
}

std::uint64_t randomId() {
  static std::mutex m;
  static std::uint64_t block[512];
  static std::size_t left = 0;
  const std::lock_guard<std::mutex> lock(m);
  for (;;) {
    if (left == 0) {
      auto* bytes = reinterpret_cast<unsigned char*>(block);
      for (std::size_t got = 0; got < sizeof block;) {
        const ssize_t n = getrandom(bytes + got, sizeof block - got, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw std::runtime_error(std::string("getrandom: ") + std::strerror(errno));
        got += static_cast<std::size_t>(n);
      }
      left = std::size(block);
    }
    const std::uint64_t v = block[--left];
    if (v != 0) return v;
  }
}

void checkEndpoint(const std::string& endpoint, bool bind, const std::string& flag) {
  const std::string allowed = bind ? "tcp://ADDRESS:PORT with PORT in [1, 65535] or *, or ipc://PATH"
                                   : "tcp://HOST:PORT with PORT in [1, 65535], or ipc://PATH";
  const auto fail = [&](const std::string& why) {
    throw std::invalid_argument(flag + " '" + endpoint + "': " + why + "; allowed: " + allowed);
  };
  if (endpoint.rfind("ipc://", 0) == 0) {
    if (endpoint.size() == 6) fail("no path");
    return;
  }
  if (endpoint.rfind("tcp://", 0) != 0) fail("unknown transport");
  const std::string rest = endpoint.substr(6);
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) fail("no HOST:PORT");
  const std::string host = rest.substr(0, colon), port = rest.substr(colon + 1);
  if (host.find_first_of(" /\t") != std::string::npos) fail("bad host '" + host + "'");
  if (port == "*") {
    if (!bind) fail("a worker needs the coordinator's port, not *");
    return;
  }
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
    fail("port '" + port + "' is not a number");
  const long p = std::stol(port);
  if (p < 1 || p > 65535) fail("port " + port + " is out of range");
}

}  // namespace gaitsweep::proto
