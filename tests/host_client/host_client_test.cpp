// The host-side client: commands matched to their acks, the challenge-response it runs, and
// the challenges it refuses to sign.
#include "psocal/host/host_client.hpp"

#include "psocal/hal/doubles/can_link_spy.hpp"
#include "psocal/hal/doubles/mac_stub.hpp"
#include "psocal/protocol/auth_response.hpp"
#include "psocal/protocol/hal_frames.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <deque>
#include <functional>
#include <vector>

namespace psocal::host {
namespace {

using protocol::AckCode;
using protocol::Opcode;

constexpr std::uint8_t kNode = 3;
constexpr std::uint32_t kUnitId = 0x1234;

protocol::AuthChallengeFrame challenge_with(std::uint8_t tag, std::uint8_t fill) {
  protocol::AuthChallengeFrame c;
  c.tag = tag;
  for (std::uint8_t& b : c.challenge) b = fill;
  return c;
}

template <typename Message>
hal::CanFrame from_unit(const Message& message, std::uint8_t node = kNode) {
  return protocol::to_hal(protocol::encode(message, node));
}

// A unit in a script: answers each frame the client sent with what `answer` queues, then lets
// the client read them. Waits never run out unless the answer never comes.
class ScriptedUnit final : public AnswerWait {
 public:
  ScriptedUnit(hal::CanLinkSpy& link, HostClient& client) : link_(link), client_(client) {}

  std::function<void(const protocol::AnyFrame& sent, std::deque<hal::CanFrame>& inbox)> answer;
  std::vector<const char*> waited_for;

  bool until(const std::function<bool()>& done, const char* what) override {
    waited_for.push_back(what);
    for (; answered_ < link_.sent.size(); ++answered_) {
      protocol::AnyFrame sent;
      EXPECT_EQ(protocol::decode_any(protocol::to_protocol(link_.sent[answered_]), sent),
                protocol::DecodeError::kOk);
      if (answer) answer(sent, link_.inbox);
    }
    client_.tick();
    return done();
  }

 private:
  hal::CanLinkSpy& link_;
  HostClient& client_;
  std::size_t answered_ = 0;
};

protocol::AckFrame ack_of(const protocol::CommandFrame& command, std::uint8_t detail = 0) {
  protocol::AckFrame ack;
  ack.opcode = command.opcode;
  ack.tag = command.tag;
  ack.code = AckCode::kOk;
  ack.detail = detail;
  return ack;
}

// The forged-challenge oracle closed: the client signs only a challenge answering its own
// request, and none when a second one (a forger's) arrives for the same tag.
TEST(HostClient, SignsOnlyASingleChallengeAnsweringItsOwnRequest) {
  hal::CanLinkSpy link;
  HostClient host(link, kNode);
  link.inbox.push_back(from_unit(challenge_with(1, 0xEE)));  // unrequested: tag 1 not yet sent
  host.tick();
  const std::uint8_t tag = host.send(Opcode::kAuthChallenge, {5, 0, 0, 0, 0, 0});
  ASSERT_EQ(tag, 1);
  EXPECT_FALSE(host.challenge(tag)) << "a challenge from before the request is not signed";
  link.inbox.push_back(from_unit(challenge_with(tag, 0x11)));
  host.tick();
  ASSERT_TRUE(host.challenge(tag));
  EXPECT_EQ(host.challenge(tag)->challenge[0], 0x11);
  link.inbox.push_back(from_unit(challenge_with(tag, 0xEE)));  // the forger's
  host.tick();
  EXPECT_FALSE(host.challenge(tag)) << "two challenges for one request: sign neither";
  EXPECT_EQ(host.challenges_for(tag), 2);
  const std::uint8_t other = host.send(Opcode::kStatusRequest);
  link.inbox.push_back(from_unit(challenge_with(other, 0x22)));
  host.tick();
  EXPECT_FALSE(host.challenge(other)) << "no auth_challenge was sent with that tag";
}

TEST(HostClient, KeepsOnlyItsUnitsFramesAndCountsStatuses) {
  hal::CanLinkSpy link;
  HostClient host(link, kNode);
  protocol::StatusFrame status;
  status.poses_accepted = 4;
  link.inbox.push_back(from_unit(status, 7));  // another unit's
  host.tick();
  EXPECT_FALSE(host.status());
  link.inbox.push_back(from_unit(status));
  host.tick();
  ASSERT_TRUE(host.status());
  EXPECT_EQ(host.status()->poses_accepted, 4);
  EXPECT_EQ(host.statuses_received(), 1u);
  EXPECT_FALSE(host.take(from_unit(status, 7)));
}

TEST(HostClient, ACommandWaitsForTheAckWithItsTagAndOpcode) {
  hal::CanLinkSpy link;
  HostClient host(link, kNode, 200);
  ScriptedUnit unit(link, host);
  unit.answer = [](const protocol::AnyFrame& sent, std::deque<hal::CanFrame>& inbox) {
    protocol::AckFrame wrong_opcode = ack_of(sent.command);
    wrong_opcode.opcode = Opcode::kAbort;
    inbox.push_back(from_unit(wrong_opcode));
    protocol::AckFrame wrong_tag = ack_of(sent.command);
    ++wrong_tag.tag;
    inbox.push_back(from_unit(wrong_tag));
  };
  EXPECT_FALSE(host.command(unit, Opcode::kStatusRequest)) << "neither ack is this command's";
  unit.answer = [](const protocol::AnyFrame& sent, std::deque<hal::CanFrame>& inbox) {
    inbox.push_back(from_unit(ack_of(sent.command)));
  };
  const auto ack = host.command(unit, Opcode::kStatusRequest);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->tag, 201) << "tags count on from the first one given";
  EXPECT_EQ(ack->code, AckCode::kOk);
}

// The whole exchange: the response carries the MAC over the request bound to the challenge,
// the unit, the record counter the ack gave and (for a commit) the result frames read.
TEST(HostClient, AuthorisesACommitBoundToTheResultItRead) {
  hal::CanLinkSpy link;
  HostClient host(link, kNode);
  ScriptedUnit unit(link, host);
  const std::uint8_t key_bytes[] = {1, 2, 3, 4};
  hal::MacStub key(key_bytes, sizeof key_bytes);
  std::vector<protocol::AuthResponseFrame> responses;
  unit.answer = [&](const protocol::AnyFrame& sent, std::deque<hal::CanFrame>& inbox) {
    if (sent.function == protocol::Function::kCommand) {
      inbox.push_back(from_unit(ack_of(sent.command, 9)));
      inbox.push_back(from_unit(challenge_with(sent.command.tag, 0x5A)));
    } else if (sent.function == protocol::Function::kAuthResponse) {
      responses.push_back(sent.auth_response);
      protocol::AckFrame ack;
      ack.opcode = Opcode::kCommit;
      ack.tag = sent.auth_response.tag;
      inbox.push_back(from_unit(ack));
    }
  };
  EXPECT_EQ(host.authorise(unit, Opcode::kCommit, 0, kUnitId, key).step, AuthStep::kNoResultToBind);
  EXPECT_TRUE(link.sent.empty()) << "nothing is asked before there is a result to bind";

  for (std::uint8_t i = 0; i < protocol::kResultItems; ++i) {
    protocol::ResultFrame r;
    r.item = static_cast<protocol::ResultItem>(i);
    r.value = i;
    link.inbox.push_back(from_unit(r));
  }
  host.tick();
  ASSERT_TRUE(host.results().complete());
  const AuthOutcome outcome = host.authorise(unit, Opcode::kCommit, 0, kUnitId, key);
  ASSERT_EQ(outcome.step, AuthStep::kRan);
  EXPECT_EQ(outcome.ack.opcode, Opcode::kCommit);
  ASSERT_EQ(responses.size(), 1u);

  protocol::AuthRequest expected;
  expected.node_id = kNode;
  expected.unit_id = kUnitId;
  expected.opcode = Opcode::kCommit;
  expected.record_counter = 9;
  std::memset(expected.challenge, 0x5A, sizeof expected.challenge);
  ASSERT_TRUE(host.results().subject(expected.subject));
  std::uint8_t mac[protocol::kResponseBytes];
  ASSERT_EQ(protocol::auth_response_mac(key, expected, mac), hal::Result::kOk);
  EXPECT_EQ(std::memcmp(mac, responses[0].mac, sizeof mac), 0);
}

TEST(HostClient, RefusesToSignWhenTwoChallengesAnswerOrTheKeyFails) {
  hal::CanLinkSpy link;
  HostClient host(link, kNode);
  ScriptedUnit unit(link, host);
  const std::uint8_t key_bytes[] = {7};
  hal::MacStub key(key_bytes, sizeof key_bytes);
  int challenges = 2;
  unit.answer = [&](const protocol::AnyFrame& sent, std::deque<hal::CanFrame>& inbox) {
    if (sent.function != protocol::Function::kCommand) return;
    inbox.push_back(from_unit(ack_of(sent.command)));
    for (int i = 0; i < challenges; ++i) {
      inbox.push_back(from_unit(challenge_with(sent.command.tag, 1)));
    }
  };
  EXPECT_EQ(host.authorise(unit, Opcode::kRevert, 0, kUnitId, key).step, AuthStep::kManyChallenges);
  challenges = 0;
  EXPECT_EQ(host.authorise(unit, Opcode::kRevert, 0, kUnitId, key).step, AuthStep::kNoChallenge);
  challenges = 1;
  key.fail = hal::Result::kUnavailable;
  EXPECT_EQ(host.authorise(unit, Opcode::kRevert, 0, kUnitId, key).step, AuthStep::kKeyCannotSign);
  EXPECT_EQ(key.calls, 1u);
}

}  // namespace
}  // namespace psocal::host
