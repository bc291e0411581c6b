// The message a challenge-response MAC is computed over, built by the unit and by every host
// tool with this one function, so they cannot disagree on what a response authorises.
//
// Layout (kAuthMessageSize bytes): "psocal-auth-2" (13 ASCII bytes), node id (1), unit id
// (u32 LE), challenge (7), opcode (1), its arguments arg[0..4] (5), record counter (u32 LE),
// subject (80: for kCommit the data bytes of the ten result frames of the result committed,
// items 0..9 in order; zero for every other opcode).
#pragma once

#include "psocal/protocol/codec.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::protocol {

constexpr std::size_t kAuthArgBytes = 5;  ///< Arguments a challenge request can bind.
/// Result items a commit is bound to: 0..9, everything a stored record holds. Fixed, so a
/// result item added later does not change the message.
constexpr std::size_t kAuthSubjectItems = 10;
static_assert(kResultItems >= kAuthSubjectItems, "the bound items are result items");
constexpr std::size_t kAuthSubjectSize = 8u * kAuthSubjectItems;
constexpr std::size_t kAuthMessageSize =
    13 + 1 + 4 + kChallengeBytes + 1 + kAuthArgBytes + 4 + kAuthSubjectSize;

/// Everything one response authorises.
struct AuthRequest {
  std::uint8_t node_id = 0;   ///< The unit's node id.
  std::uint32_t unit_id = 0;  ///< The unit's configured identity (serial number).
  std::uint8_t challenge[kChallengeBytes] = {};  ///< The unit's challenge.
  Opcode opcode = Opcode::kStatusRequest;        ///< The command authorised.
  std::uint8_t args[kAuthArgBytes] = {};         ///< Its arg[0..4].
  std::uint32_t record_counter = 0;  ///< The unit's next record write counter when challenged.
  std::uint8_t subject[kAuthSubjectSize] = {};  ///< The result a kCommit stores; else zero.
};

/// Writes the bytes the MAC of `request` is computed over.
void authorisation_message(const AuthRequest& request, std::uint8_t (&out)[kAuthMessageSize]);

/// The subject of a commit: the data bytes of result frames 0..9, item i at 8 i.
void result_subject(const Frame (&results)[kResultItems], std::uint8_t (&out)[kAuthSubjectSize]);

}  // namespace psocal::protocol
