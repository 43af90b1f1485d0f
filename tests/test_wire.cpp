// Framing of the wire protocol against hostile bytes.

#include <random>

#include <gtest/gtest.h>

#include "gaitsweep/proto/wire.hpp"

namespace gaitsweep::proto {
namespace {

wire::Envelope sampleResult() {
  wire::Envelope e;
  wire::Result* r = e.mutable_result();
  r->set_task_id(7);
  r->set_lease_id(9);
  r->set_solver_status("success");
  r->set_cost(2.5);
  for (int i = 0; i < 192; ++i) r->add_p(0.01 * i);
  return e;
}

TEST(Wire, RoundTrip) {
  const std::string bytes = encode(sampleResult());
  const Decoded d = decode(bytes.data(), bytes.size());
  ASSERT_TRUE(d.ok()) << decodeErrorName(d.error);
  EXPECT_EQ(d.envelope.protocol_version(), kProtocolVersion);
  ASSERT_EQ(d.envelope.body_case(), wire::Envelope::kResult);
  EXPECT_EQ(d.envelope.result().p_size(), 192);
  EXPECT_EQ(d.envelope.result().lease_id(), 9u);
}

TEST(Wire, HostileFramesAreNamedNotFatal) {
  const std::string good = encode(sampleResult());
  const std::string garbage = "\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\x01";
  EXPECT_EQ(decode(garbage.data(), garbage.size()).error, DecodeError::kMalformed);
  const std::string truncated = good.substr(0, good.size() / 2);
  EXPECT_EQ(decode(truncated.data(), truncated.size()).error, DecodeError::kMalformed);
  wire::Envelope wrong = sampleResult();
  wrong.set_protocol_version(kProtocolVersion + 1);
  const std::string wrong_bytes = wrong.SerializeAsString();
  EXPECT_EQ(decode(wrong_bytes.data(), wrong_bytes.size()).error, DecodeError::kWrongVersion);
  const std::string empty = encode(wire::Envelope{});
  EXPECT_EQ(decode(empty.data(), empty.size()).error, DecodeError::kEmptyBody);
  EXPECT_EQ(decode(good.data(), good.size(), good.size() - 1).error, DecodeError::kTooLarge);
  EXPECT_EQ(decode(nullptr, 0).error, DecodeError::kWrongVersion);  // an empty frame: version 0
}

TEST(Wire, RandomBytesNeverCrashTheDecoder) {
  std::mt19937_64 rng(3);
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string bytes(rng() % 64, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    const Decoded d = decode(bytes.data(), bytes.size());
    accepted += d.ok();
  }
  EXPECT_LT(accepted, 200);  // random bytes are almost never a valid current envelope
}

}  // namespace
}  // namespace gaitsweep::proto
