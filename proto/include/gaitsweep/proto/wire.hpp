#pragma once
/// \file
/// Framing of the wire protocol: encode an Envelope, and decode untrusted bytes defensively
/// (size limit, parse errors, protocol version, empty body) into a typed outcome that names
/// the problem, never an exception.

#include <cstddef>
#include <string>

#include "gaitsweep.pb.h"

namespace gaitsweep::proto {

constexpr unsigned kProtocolVersion = 1;
constexpr std::size_t kMaxMessageBytes = 1 << 20;  //!< 1 MiB: a result is ~2 KiB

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

}  // namespace gaitsweep::proto
