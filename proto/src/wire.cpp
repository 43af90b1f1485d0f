#include "gaitsweep/proto/wire.hpp"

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

}  // namespace gaitsweep::proto
