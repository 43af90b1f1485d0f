#pragma once
/// \file
/// Framing of the wire protocol: encode an Envelope, and decode untrusted bytes defensively
/// (size limit, parse errors, protocol version, empty body) into a typed outcome that names
/// the problem, never an exception.

#include <cstddef>
#include <cstdint>
#include <string>

#include "gaitsweep.pb.h"

namespace gaitsweep::proto {

constexpr unsigned kProtocolVersion = 2;
constexpr std::size_t kMaxMessageBytes = 1 << 20;  //!< 1 MiB: what a worker takes (a Welcome holds the URDF)
constexpr std::size_t kMaxInboundBytes = 256 << 10;  //!< 256 KiB: what the coordinator takes (a result is ~3 KiB)
/// A rollout's ZMP-tracking log (RolloutOutcome.log): rows of [t, planned ZMP x, CoP x], at
/// most this many (8000 × 24 bytes fits kMaxInboundBytes with room to spare).
constexpr int kRolloutLogWidth = 3;
constexpr int kMaxRolloutLogRows = 8000;

/// Why a frame was dropped (kOk when it was not).
enum class DecodeError { kOk, kTooLarge, kMalformed, kWrongVersion, kEmptyBody };
const char* decodeErrorName(DecodeError error);

struct Decoded {
  DecodeError error = DecodeError::kOk;
  wire::Envelope envelope;
  bool ok() const { return error == DecodeError::kOk; }
};

/// Parses one frame. Never throws.
Decoded decode(const void* data, std::size_t size, std::size_t max_bytes = kMaxMessageBytes);

/// Serializes an envelope after stamping the protocol version.
std::string encode(wire::Envelope envelope);

/// 64 random bits from the kernel's CSPRNG, never 0: session tokens and lease ids, which a
/// peer must not be able to guess.
std::uint64_t randomId();

/// Checks a ZeroMQ endpoint where it is given: `tcp://HOST:PORT` with PORT in [1, 65535]
/// (or `*` when binding: an ephemeral port), or `ipc://PATH`. Throws std::invalid_argument
/// naming the flag, the endpoint and what is allowed.
void checkEndpoint(const std::string& endpoint, bool bind, const std::string& flag);

}  // namespace gaitsweep::proto
