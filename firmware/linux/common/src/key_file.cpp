#include "psocal/linux/key_file.hpp"

#include <cctype>
#include <fstream>
#include <sstream>

namespace psocal::linux_board {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

bool read_key_file(const std::string& path, std::vector<std::uint8_t>& key, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot read key file " + path;
    return false;
  }
  std::stringstream text;
  text << in.rdbuf();
  std::string digits;
  for (char c : text.str()) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    if (hex_value(c) < 0) {
      error = "key file " + path + " is not hexadecimal";
      return false;
    }
    digits.push_back(c);
  }
  if (digits.empty() || digits.size() % 2 != 0 || digits.size() > 128) {
    error = "key file " + path + " must hold 1..64 bytes as pairs of hex digits";
    return false;
  }
  key.clear();
  for (std::size_t i = 0; i < digits.size(); i += 2) {
    key.push_back(static_cast<std::uint8_t>(hex_value(digits[i]) * 16 + hex_value(digits[i + 1])));
  }
  return true;
}

}  // namespace psocal::linux_board
