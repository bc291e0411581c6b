#include "psocal/firmware/authoriser.hpp"
#include "psocal/hal/doubles/digital_io_stub.hpp"
#include "psocal/hal/doubles/entropy_stub.hpp"
#include "psocal/hal/mbedtls/hmac_authenticator.hpp"
#include "psocal/protocol/auth_response.hpp"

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

// The host's side of the handshake: the MAC over the one authorisation message.
void host_response(const protocol::AuthRequest& request, std::uint8_t (&out)[7]) {
  hal::HmacAuthenticator host(kKey, sizeof kKey);
  ASSERT_EQ(protocol::auth_response_mac(host, request, out), hal::Result::kOk);
}

constexpr std::uint32_t kUnitId = 0x5EC0171Du;

struct AuthRig {
  hal::DigitalIoStub io;
  hal::HmacAuthenticator mac{kKey, sizeof kKey};
  hal::EntropyStub entropy{42};
  Authoriser auth{io, &mac, &entropy};
  std::uint64_t now = 5000000;
  std::uint8_t no_subject[protocol::kAuthSubjectSize] = {};
  AuthRig() { auth.configure(AuthConfig{}, 7, kUnitId); }

  // Opens a challenge for `opcode` at record counter 3; returns the request as the host
  // rebuilds it from what it asked for and what the challenge frame said.
  protocol::AuthRequest open(protocol::Opcode opcode, AckCode expect = AckCode::kOk) {
    protocol::AuthRequest request;
    request.opcode = opcode;
    request.record_counter = 3;
    protocol::AuthChallengeFrame frame;
    EXPECT_EQ(auth.challenge(now, request, frame), expect);
    request.node_id = 7;
    request.unit_id = kUnitId;
    std::memcpy(request.challenge, frame.challenge, sizeof request.challenge);
    return request;
  }
  AckCode answer(const protocol::AuthRequest& request, std::uint64_t at,
                 protocol::CommandFrame* ran = nullptr) {
    protocol::AuthResponseFrame response;
    response.tag = 9;
    host_response(request, response.mac);
    protocol::CommandFrame command;
    const AckCode code = auth.respond(at, response, 3, no_subject, command);
    if (ran) *ran = command;
    return code;
  }
};

// The worked example of docs/can-protocol.md, its HMAC computed independently (Python's hmac).
TEST(AuthorisationMessage, MatchesTheDocumentedExample) {
  protocol::AuthRequest r;
  r.node_id = 3;
  r.unit_id = 0x00C0FFEEu;
  const std::uint8_t challenge[7] = {0x01, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD};
  std::memcpy(r.challenge, challenge, 7);
  r.opcode = protocol::Opcode::kRevert;
  r.record_counter = 7;
  std::uint8_t message[protocol::kAuthMessageSize];
  protocol::authorisation_message(r, message);
  ASSERT_EQ(sizeof message, 115u);
  const std::uint8_t head[35] = {0x70, 0x73, 0x6f, 0x63, 0x61, 0x6c, 0x2d, 0x61, 0x75,
                                 0x74, 0x68, 0x2d, 0x32, 0x03, 0xee, 0xff, 0xc0, 0x00,
                                 0x01, 0x23, 0x45, 0x67, 0x89, 0xab, 0xcd, 0x06, 0x00,
                                 0x00, 0x00, 0x00, 0x00, 0x07, 0x00, 0x00, 0x00};
  EXPECT_EQ(std::memcmp(message, head, sizeof head), 0);
  for (std::size_t i = sizeof head; i < sizeof message; ++i) EXPECT_EQ(message[i], 0) << i;
  std::uint8_t key[32];
  for (int i = 0; i < 32; ++i) key[i] = static_cast<std::uint8_t>(i);
  hal::HmacAuthenticator mac(key, sizeof key);
  std::uint8_t out[hal::kMacSize];
  ASSERT_EQ(mac.mac(message, sizeof message, out), hal::Result::kOk);
  const std::uint8_t expected[7] = {0x38, 0xd6, 0xa9, 0xdd, 0xd4, 0xcd, 0x7c};
  EXPECT_EQ(std::memcmp(out, expected, 7), 0);
}

TEST(Authoriser, TheInterlockCountsOnlyWhenAllowed) {
  AuthRig rig;
  EXPECT_FALSE(rig.auth.interlocked());
  rig.io.interlock = true;
  EXPECT_TRUE(rig.auth.interlocked());
  AuthConfig challenge_only;
  challenge_only.modes = kAuthChallenge;
  rig.auth.configure(challenge_only, 7, kUnitId);
  EXPECT_FALSE(rig.auth.interlocked()) << "interlock not allowed by configuration";
}

TEST(Authoriser, AValidResponseAuthorisesExactlyTheBoundCommandOnce) {
  AuthRig rig;
  const protocol::AuthRequest request = rig.open(protocol::Opcode::kRevert);
  protocol::CommandFrame ran;
  EXPECT_EQ(rig.answer(request, rig.now + 1000, &ran), AckCode::kOk);
  EXPECT_EQ(ran.opcode, protocol::Opcode::kRevert);
  EXPECT_EQ(ran.tag, 9);
  EXPECT_EQ(rig.answer(request, rig.now + 2000), AckCode::kBadState) << "single use";
}

TEST(Authoriser, AResponseForAnotherCommandNodeUnitOrChallengeFails) {
  for (int variant = 0; variant < 5; ++variant) {
    AuthRig rig;
    protocol::AuthRequest request = rig.open(protocol::Opcode::kCommit);
    switch (variant) {
      case 0: request.opcode = protocol::Opcode::kFactoryReset; break;
      case 1: request.node_id = 8; break;
      case 2: request.unit_id ^= 1u; break;
      case 3: request.challenge[6] ^= 0x80u; break;
      case 4: request.args[4] = 1; break;
    }
    EXPECT_EQ(rig.answer(request, rig.now), AckCode::kNotAuthorised) << variant;
    EXPECT_EQ(rig.auth.failures(), 1u);
  }
}

TEST(Authoriser, AChangedRecordCounterOrSubjectIsStaleAndNotCounted) {
  AuthRig rig;
  protocol::AuthRequest request = rig.open(protocol::Opcode::kCommit);
  protocol::AuthResponseFrame response;
  host_response(request, response.mac);
  protocol::CommandFrame command;
  EXPECT_EQ(rig.auth.respond(rig.now, response, 4, rig.no_subject, command), AckCode::kStale);
  request = rig.open(protocol::Opcode::kCommit);
  host_response(request, response.mac);
  std::uint8_t other[protocol::kAuthSubjectSize] = {1};
  EXPECT_EQ(rig.auth.respond(rig.now, response, 3, other, command), AckCode::kStale);
  EXPECT_EQ(rig.auth.failures(), 0u);
}

TEST(Authoriser, ChallengesComeFromTheEntropySourceAndNothingElse) {
  AuthRig rig;
  hal::EntropyStub same_seed{42};
  std::uint8_t expected[protocol::kChallengeBytes];
  ASSERT_EQ(same_seed.fill(expected, sizeof expected), hal::Result::kOk);
  const protocol::AuthRequest request = rig.open(protocol::Opcode::kRevert);
  EXPECT_EQ(std::memcmp(request.challenge, expected, sizeof expected), 0);
  rig.entropy.fail = hal::Result::kIoError;
  rig.open(protocol::Opcode::kRevert, AckCode::kEntropyUnavailable);
  EXPECT_EQ(rig.answer(request, rig.now), AckCode::kBadState) << "the failed call closed it";
  Authoriser without(rig.io, &rig.mac, nullptr);
  without.configure(AuthConfig{}, 7, kUnitId);
  protocol::AuthChallengeFrame frame;
  EXPECT_EQ(without.challenge(rig.now, request, frame), AckCode::kEntropyUnavailable);
}

TEST(Authoriser, FailuresAreRateLimitedWithADoublingBackOff) {
  AuthRig rig;
  protocol::AuthRequest request = rig.open(protocol::Opcode::kRevert);
  protocol::AuthResponseFrame garbage;
  protocol::CommandFrame command;
  EXPECT_EQ(rig.auth.respond(rig.now, garbage, 3, rig.no_subject, command),
            AckCode::kNotAuthorised);
  // Locked out for 1 s: even a fresh challenge is refused.
  rig.now += 500000;
  rig.open(protocol::Opcode::kRevert, AckCode::kRateLimited);
  rig.now += 500001;
  rig.open(protocol::Opcode::kRevert);
  EXPECT_EQ(rig.auth.respond(rig.now, garbage, 3, rig.no_subject, command),
            AckCode::kNotAuthorised);
  // Second failure: 2 s.
  rig.now += 1500000;
  rig.open(protocol::Opcode::kRevert, AckCode::kRateLimited);
  rig.now += 500001;
  request = rig.open(protocol::Opcode::kRevert);
  EXPECT_EQ(rig.answer(request, rig.now), AckCode::kOk);
}

TEST(Authoriser, AnExpiredChallengeCannotBeAnswered) {
  AuthRig rig;
  const protocol::AuthRequest request = rig.open(protocol::Opcode::kRevert);
  EXPECT_EQ(rig.answer(request, rig.now + 11000000ull), AckCode::kBadState);
}

}  // namespace
}  // namespace psocal::firmware
