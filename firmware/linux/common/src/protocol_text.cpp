#include "psocal/linux/protocol_text.hpp"

#include "psocal/quality.hpp"

namespace psocal::linux_board {

std::string verdict_text(std::uint8_t verdict) {
  if (verdict == 0) return "pass";
  std::string out;
  for (unsigned bit = 0; bit < 8; ++bit) {
    if (!(verdict & (1u << bit))) continue;
    if (!out.empty()) out += '+';
    const char* name = to_string(static_cast<QualityFailure>(1u << bit));
    out += name != nullptr ? name : "bit" + std::to_string(bit);
  }
  return out;
}

std::string flags_text(std::uint8_t flags) {
  std::string out;
  for (unsigned bit = 0; bit < 8; ++bit) {
    const char* name = protocol::to_string(static_cast<protocol::StatusFlags>(1u << bit));
    if (!(flags & (1u << bit)) || name == nullptr) continue;
    if (!out.empty()) out += ',';
    out += name;
  }
  return out;
}

}  // namespace psocal::linux_board
