#include "psocal/protocol/auth_message.hpp"

namespace psocal::protocol {
namespace {

constexpr char kLabel[] = "psocal-auth-2";
static_assert(sizeof kLabel - 1 == 13, "the label is 13 bytes of the layout");

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (unsigned i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace

void authorisation_message(const AuthRequest& r, std::uint8_t (&out)[kAuthMessageSize]) {
  std::size_t at = 0;
  for (std::size_t i = 0; i < sizeof kLabel - 1; ++i)
    out[at++] = static_cast<std::uint8_t>(kLabel[i]);
  out[at++] = r.node_id;
  put_u32(out + at, r.unit_id);
  at += 4;
  for (std::uint8_t b : r.challenge) out[at++] = b;
  out[at++] = static_cast<std::uint8_t>(r.opcode);
  for (std::uint8_t b : r.args) out[at++] = b;
  put_u32(out + at, r.record_counter);
  at += 4;
  for (std::uint8_t b : r.subject) out[at++] = b;
}

void result_subject(const Frame (&results)[kResultItems], std::uint8_t (&out)[kAuthSubjectSize]) {
  for (std::size_t item = 0; item < kAuthSubjectItems; ++item) {
    for (std::size_t b = 0; b < 8; ++b) out[8 * item + b] = results[item].data[b];
  }
}

}  // namespace psocal::protocol
