// The host side of the protocol as a bus node: sends commands (each with its own tag), and
// keeps what the unit answered: acks by tag, the newest status, heartbeat and temperature,
// the result frames of the newest parameter set, and the challenges answering its own
// requests. Over that, the two exchanges every host runs: a command waited for until its ack,
// and a command authorised by challenge-response. psocalctl and the simulator both use it;
// how to wait (poll a socket, or run the simulated world) is theirs.
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/hal/message_authenticator.hpp"
#include "psocal/protocol/any_frame.hpp"
#include "psocal/protocol/auth_message.hpp"
#include "psocal/protocol/codec.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>

namespace psocal::host {

/// One calibration as the eleven result frames carry it.
struct ResultSet {
  std::array<std::optional<protocol::ResultFrame>, protocol::kResultItems> items{};
  /// True once every item has arrived.
  bool complete() const;
  /// Ka (items 0..5), Da (6..8) and the residual (9) values; NaN for missing items.
  double value(protocol::ResultItem item) const;
  /// The commit subject of these frames as received (see auth_message.hpp); false unless
  /// complete.
  bool subject(std::uint8_t (&out)[protocol::kAuthSubjectSize]) const;
  /// The frames as they arrived, for subject().
  std::array<std::optional<protocol::Frame>, protocol::kResultItems> frames{};
};

/// How a client waits for an answer: runs its world (reads the socket, steps the simulation),
/// calling HostClient::tick() or take() on what arrives, until `done` holds; false when the
/// wait ran out first. `what` names the answer awaited, for a caller that reports it.
class AnswerWait {
 public:
  virtual ~AnswerWait() = default;
  virtual bool until(const std::function<bool()>& done, const char* what) = 0;
};

/// Where an authorised command stopped; kRan when its response was acknowledged.
enum class AuthStep : std::uint8_t {
  kRan,                  ///< The command ran; the ack (its code still to check) came back.
  kNoResultToBind,       ///< A commit, but no complete result frames to bind it to.
  kChallengeUnanswered,  ///< No ack to the kAuthChallenge request.
  kChallengeRefused,     ///< The unit refused to issue a challenge (the ack says why).
  kNoChallenge,          ///< The ack came, but no challenge answering the request.
  kManyChallenges,       ///< More than one challenge answered it: someone else speaks for the unit.
  kKeyCannotSign,        ///< The authenticator failed.
  kResponseUnanswered,   ///< No ack to the response.
};

struct AuthOutcome {
  AuthStep step = AuthStep::kRan;
  /// kRan: the command's ack; kChallengeRefused: the challenge request's ack.
  protocol::AckFrame ack{};
};

class HostClient {
 public:
  /// A client of the unit at `unit_node` over `link`; its first command carries `first_tag`
  /// (0 is never used, so that a zeroed frame never matches).
  HostClient(hal::CanLink& link, std::uint8_t unit_node, std::uint8_t first_tag = 1);

  std::uint8_t node() const { return node_; }

  /// Sends a command to the unit; returns its tag.
  std::uint8_t send(protocol::Opcode opcode, const std::array<std::uint8_t, 6>& args = {});
  /// Reads every frame waiting on the link, as take() does.
  void tick();
  /// Keeps what `frame` says when it comes from this client's unit; returns it decoded, or
  /// nothing for another node's frame or one that does not decode.
  std::optional<protocol::AnyFrame> take(const hal::CanFrame& frame);

  /// Sends a command and waits for the ack carrying its tag and opcode; none when the wait
  /// ran out.
  std::optional<protocol::AckFrame> command(AnswerWait& wait, protocol::Opcode opcode,
                                            const std::array<std::uint8_t, 6>& args = {});
  /// Runs `opcode` (with arg0) authorised by challenge-response under `key`: asks for a
  /// challenge bound to it, signs it only when exactly one challenge answers the request, and
  /// sends the response, which runs the command. A commit is bound to the result frames
  /// received last (results(): read_parameters 1 first).
  AuthOutcome authorise(AnswerWait& wait, protocol::Opcode opcode, std::uint8_t arg0,
                        std::uint32_t unit_id, hal::MessageAuthenticator& key);

  /// The ack of the command sent with `tag`, once it has arrived.
  std::optional<protocol::AckFrame> ack(std::uint8_t tag) const;
  /// The challenge answering the kAuthChallenge this node sent with `tag`: none when it did
  /// not send one with that tag, or when more than one arrived for it (someone else on the
  /// bus is answering in the unit's name, so nothing is signed).
  std::optional<protocol::AuthChallengeFrame> challenge(std::uint8_t tag) const;
  /// How many challenges answered the kAuthChallenge sent with `tag`.
  int challenges_for(std::uint8_t tag) const;
  /// Sends the response authorising `request` under `key`; returns its tag (the ack of the
  /// command it runs carries it), or nothing when the key cannot sign.
  std::optional<std::uint8_t> respond(const protocol::AuthRequest& request,
                                      hal::MessageAuthenticator& key);

  const std::optional<protocol::StatusFrame>& status() const { return status_; }
  const std::optional<protocol::HeartbeatFrame>& heartbeat() const { return heartbeat_; }
  const std::optional<protocol::TemperatureFrame>& temperature() const { return temperature_; }
  /// Status and temperature frames received so far, to tell a new one from the last.
  std::uint32_t statuses_received() const { return statuses_received_; }
  std::uint32_t temperatures_received() const { return temperatures_received_; }
  /// The result frames received since the last clear_results().
  const ResultSet& results() const { return results_; }
  void clear_results() { results_ = ResultSet{}; }

 private:
  hal::CanLink& link_;
  std::uint8_t node_;
  std::uint8_t next_tag_;
  std::uint8_t take_tag();
  void send_frame(const protocol::Frame& f);
  std::optional<protocol::AckFrame> wait_ack(AnswerWait& wait, std::uint8_t tag,
                                             protocol::Opcode opcode, const char* what);

  std::map<std::uint8_t, protocol::AckFrame> acks_;
  std::map<std::uint8_t, int> requested_;  // kAuthChallenge tags sent -> challenges seen
  std::map<std::uint8_t, protocol::AuthChallengeFrame> challenges_;
  std::optional<protocol::StatusFrame> status_;
  std::optional<protocol::HeartbeatFrame> heartbeat_;
  std::optional<protocol::TemperatureFrame> temperature_;
  std::uint32_t statuses_received_ = 0;
  std::uint32_t temperatures_received_ = 0;
  ResultSet results_;
};

}  // namespace psocal::host
