// psocalctl commit, revert, factory-reset and abort, and the challenge-response with the
// device key that authorises them (and a calibration that needs it).
#include "commands.hpp"
#include "output.hpp"

#include "psocal/hal/mbedtls/hmac_authenticator.hpp"
#include "psocal/linux/key_file.hpp"

#include <cstdio>
#include <iostream>
#include <vector>

namespace psocal::linux_board {
namespace {

using nlohmann::json;
using protocol::AckCode;
using protocol::Opcode;

// Reads the result awaiting commit (read_parameters 1) into the client, whose commit is bound
// to it, and shows it; kExitOk, or the exit code already reported.
int read_pending_result(Session& session, const Options& o) {
  host::HostClient& host = session.host();
  host.clear_results();
  const auto ack = host.command(session, Opcode::kReadParameters, {1, 0, 0, 0, 0, 0});
  if (!ack) return report_error(o, "no answer to read_parameters", kExitTimeout), kExitTimeout;
  if (ack->code != AckCode::kOk) return refused(o, "read_parameters", *ack);
  if (!session.wait_for([&] { return host.results().complete(); }, session.timeout_ms())) {
    return report_error(o, "incomplete result frames", kExitTimeout), kExitTimeout;
  }
  if (!o.json_output) {
    std::printf("committing the pending result:\n");
    print_results(results_json(host.results()));
  }
  return kExitOk;
}

// Reports where a challenge-response stopped short of running the command; its exit code.
int report_unauthorised(const Options& o, const host::AuthOutcome& outcome) {
  switch (outcome.step) {
    case host::AuthStep::kChallengeRefused: return refused(o, "auth_challenge", outcome.ack);
    case host::AuthStep::kChallengeUnanswered:
      return report_error(o, "no answer to auth_challenge", kExitTimeout), kExitTimeout;
    // Only a challenge answering this request is signed, and only when it is the only one:
    // a second means someone else on the bus speaks for the unit.
    case host::AuthStep::kNoChallenge:
      return report_error(o, "no challenge answered the request", kExitRefused), kExitRefused;
    case host::AuthStep::kManyChallenges:
      report_error(o, "more than one challenge answered the request; not signing", kExitRefused);
      return kExitRefused;
    case host::AuthStep::kKeyCannotSign:
      return report_error(o, "cannot compute the response", kExitUsage), kExitUsage;
    case host::AuthStep::kResponseUnanswered:
      return report_error(o, "no answer to the response", kExitTimeout), kExitTimeout;
    case host::AuthStep::kNoResultToBind:  // read_pending_result() reported it already
    case host::AuthStep::kRan: break;
  }
  return report_error(o, "incomplete result frames", kExitTimeout), kExitTimeout;
}

}  // namespace

std::optional<protocol::AckFrame> authorised(Session& session, const Options& o, Opcode opcode,
                                             std::uint8_t arg0, const std::string& key_file,
                                             int& rc) {
  rc = kExitOk;
  std::vector<std::uint8_t> key;
  std::string error;
  if (!read_key_file(key_file, key, error)) {
    report_error(o, error, rc = kExitUsage);
    return std::nullopt;
  }
  hal::HmacAuthenticator mac(key.data(), key.size());
  wipe_key(key);  // the authenticator holds the only copy now, and wipes it when done
  if (opcode == Opcode::kCommit && (rc = read_pending_result(session, o)) != kExitOk) {
    return std::nullopt;
  }
  const host::AuthOutcome outcome = session.host().authorise(session, opcode, arg0, o.unit_id, mac);
  if (outcome.step == host::AuthStep::kRan) return outcome.ack;
  rc = report_unauthorised(o, outcome);
  return std::nullopt;
}

int cmd_changing(Session& session, const Options& o, Opcode opcode, const std::string& key_file) {
  std::optional<protocol::AckFrame> ack;
  if (key_file.empty()) {  // the service interlock must be asserted
    ack = session.host().command(session, opcode);
    if (!ack) return report_error(o, "no answer", kExitTimeout), kExitTimeout;
  } else {
    int rc = kExitOk;
    ack = authorised(session, o, opcode, 0, key_file, rc);
    if (!ack) return rc;
  }
  if (ack->code != AckCode::kOk) return refused(o, protocol::to_string(opcode), *ack);
  if (o.json_output) {
    std::cout << json{{"command", protocol::to_string(opcode)}, {"result", "ok"}}.dump() << "\n";
  } else {
    std::printf("%s: ok\n", protocol::to_string(opcode));
  }
  return kExitOk;
}

}  // namespace psocal::linux_board
