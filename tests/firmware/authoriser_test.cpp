#include "psocal/firmware/authoriser.hpp"
#include "psocal/hal/doubles/digital_io_stub.hpp"
#include "psocal/hal/mbedtls/hmac_authenticator.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace psocal::firmware {
namespace {

using protocol::AckCode;

const std::uint8_t kKey[] = {'u', 'n', 'i', 't', '-', '7', '-', 'k', 'e', 'y'};

TEST(HmacAuthenticator, MatchesRfc4231TestCase2) {
  const char key[] = "Jefe";
  const char data[] = "what do ya want for nothing?";
  hal::HmacAuthenticator mac(reinterpret_cast<const std::uint8_t*>(key), 4);
  std::uint8_t out[hal::kMacSize];
  ASSERT_EQ(mac.mac(reinterpret_cast<const std::uint8_t*>(data), 28, out), hal::Result::kOk);
  const std::uint8_t expected[8] = {0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e};
  EXPECT_EQ(std::memcmp(out, expected, 8), 0);
  EXPECT_EQ(out[31], 0x43);
}

TEST(HmacAuthenticator, WithoutAKeyItIsUnavailable) {
  hal::HmacAuthenticator mac(nullptr, 0);
  std::uint8_t out[hal::kMacSize];
  EXPECT_EQ(mac.mac(kKey, 1, out), hal::Result::kUnavailable);
}

// The host's side of the handshake, computed the way docs/can-protocol.md describes it.
void host_response(std::uint8_t node, std::uint32_t challenge, std::uint8_t (&out)[6]) {
  hal::HmacAuthenticator host(kKey, sizeof kKey);
  std::uint8_t message[16] = {'p', 's', 'o', 'c', 'a', 'l', '-', 'a', 'u', 't', 'h', node};
  for (int i = 0; i < 4; ++i) message[12 + i] = static_cast<std::uint8_t>(challenge >> (8 * i));
  std::uint8_t mac[hal::kMacSize];
  ASSERT_EQ(host.mac(message, sizeof message, mac), hal::Result::kOk);
  std::memcpy(out, mac, 6);
}

struct AuthRig {
  hal::DigitalIoStub io;
  hal::HmacAuthenticator mac{kKey, sizeof kKey};
  Authoriser auth{io, &mac};
  std::uint64_t now = 5000000;
  AuthRig() { auth.configure(AuthConfig{}, 7); }
};

TEST(Authoriser, LockedUntilTheInterlockIsAsserted) {
  AuthRig rig;
  EXPECT_FALSE(rig.auth.unlocked(rig.now));
  rig.io.interlock = true;
  EXPECT_TRUE(rig.auth.unlocked(rig.now));
  AuthConfig challenge_only;
  challenge_only.modes = kAuthChallenge;
  rig.auth.configure(challenge_only, 7);
  EXPECT_FALSE(rig.auth.unlocked(rig.now)) << "interlock not allowed by configuration";
}

TEST(Authoriser, AValidResponseUnlocksForAWhile) {
  AuthRig rig;
  std::uint32_t challenge = 0;
  ASSERT_EQ(rig.auth.challenge(rig.now, 0xA5A55A5Au, challenge), AckCode::kOk);
  std::uint8_t response[6];
  host_response(7, challenge, response);
  EXPECT_EQ(rig.auth.respond(rig.now + 1000, response), AckCode::kOk);
  EXPECT_TRUE(rig.auth.unlocked(rig.now + 2000));
  EXPECT_FALSE(rig.auth.unlocked(rig.now + 61000000ull));
  EXPECT_EQ(rig.auth.respond(rig.now + 3000, response), AckCode::kBadState) << "single use";
}

TEST(Authoriser, AResponseForAnotherNodeOrChallengeFails) {
  AuthRig rig;
  std::uint32_t challenge = 0;
  ASSERT_EQ(rig.auth.challenge(rig.now, 1234u, challenge), AckCode::kOk);
  std::uint8_t wrong_node[6];
  host_response(8, challenge, wrong_node);
  EXPECT_EQ(rig.auth.respond(rig.now, wrong_node), AckCode::kNotAuthorised);
  EXPECT_FALSE(rig.auth.unlocked(rig.now));
  EXPECT_EQ(rig.auth.failures(), 1u);
}

TEST(Authoriser, FailuresAreRateLimitedWithADoublingBackOff) {
  AuthRig rig;
  const std::uint8_t garbage[6] = {1, 2, 3, 4, 5, 6};
  std::uint32_t challenge = 0;
  ASSERT_EQ(rig.auth.challenge(rig.now, 1u, challenge), AckCode::kOk);
  EXPECT_EQ(rig.auth.respond(rig.now, garbage), AckCode::kNotAuthorised);
  // Locked out for 1 s: even a fresh challenge is refused.
  EXPECT_EQ(rig.auth.challenge(rig.now + 500000, 2u, challenge), AckCode::kRateLimited);
  ASSERT_EQ(rig.auth.challenge(rig.now + 1000001, 3u, challenge), AckCode::kOk);
  EXPECT_EQ(rig.auth.respond(rig.now + 1000002, garbage), AckCode::kNotAuthorised);
  // Second failure: 2 s.
  EXPECT_EQ(rig.auth.challenge(rig.now + 2500000, 4u, challenge), AckCode::kRateLimited);
  ASSERT_EQ(rig.auth.challenge(rig.now + 3000003, 5u, challenge), AckCode::kOk);
  std::uint8_t good[6];
  host_response(7, challenge, good);
  EXPECT_EQ(rig.auth.respond(rig.now + 3000004, good), AckCode::kOk);
}

TEST(Authoriser, AnExpiredChallengeCannotBeAnswered) {
  AuthRig rig;
  std::uint32_t challenge = 0;
  ASSERT_EQ(rig.auth.challenge(rig.now, 99u, challenge), AckCode::kOk);
  std::uint8_t response[6];
  host_response(7, challenge, response);
  EXPECT_EQ(rig.auth.respond(rig.now + 11000000ull, response), AckCode::kBadState);
}

}  // namespace
}  // namespace psocal::firmware
