#include "boot_args.hpp"
#include "psocal/hal/hex_digit.hpp"

#include <cstring>

namespace psocal::mcu {
namespace {

bool parse_unsigned(const char* text, std::size_t length, std::uint32_t& out) {
  if (length == 0 || length > 9) return false;
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < length; ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
    value = value * 10u + static_cast<std::uint32_t>(text[i] - '0');
  }
  out = value;
  return true;
}

bool copy_path(const char* text, std::size_t length, char (&out)[128]) {
  if (length == 0 || length >= sizeof out) return false;
  std::memcpy(out, text, length);
  out[length] = '\0';
  return true;
}

bool take(BootArgs& args, const char* word, std::size_t length) {
  const char* equals = static_cast<const char*>(std::memchr(word, '=', length));
  if (equals == nullptr) return false;
  const std::size_t name_length = static_cast<std::size_t>(equals - word);
  const char* value = equals + 1;
  const std::size_t value_length = length - name_length - 1;
  auto is = [&](const char* name) {
    return std::strlen(name) == name_length && std::memcmp(word, name, name_length) == 0;
  };
  std::uint32_t number = 0;
  if (is("flash")) return copy_path(value, value_length, args.flash);
  if (is("key")) return copy_path(value, value_length, args.key);
  if (is("temperature")) return copy_path(value, value_length, args.temperature);
  if (!parse_unsigned(value, value_length, number)) return false;
  if (is("node") && number <= 15u) {
    args.node = number;
  } else if (is("strap") && number <= 1u) {
    args.strap = number == 1u;
  } else if (is("interlock") && number <= 1u) {
    args.interlock = number == 1u;
  } else if (is("gate") && number >= 1000u && number <= 1000000u) {
    args.gate_us = number;
  } else if (is("window") && number >= 2u) {
    args.window = number;
  } else if (is("powerloss")) {
    args.power_loss_after = number;
  } else if (is("flashfail") && number <= 1u) {
    args.flash_fails = number == 1u;
  } else {
    return false;
  }
  return true;
}

}  // namespace

BootArgs parse_boot_args(const char* line) {
  BootArgs args;
  bool first = true;
  while (*line != '\0') {
    while (*line == ' ') ++line;
    const char* start = line;
    while (*line != '\0' && *line != ' ') ++line;
    const std::size_t length = static_cast<std::size_t>(line - start);
    if (length == 0) break;
    if (first) {
      first = false;  // the program's name
      continue;
    }
    if (!take(args, start, length)) ++args.unknown;
  }
  return args;
}

std::size_t decode_hex_key(const char* text, std::size_t text_length, std::uint8_t* key,
                           std::size_t capacity) {
  std::size_t digits = 0;
  int high = -1;
  for (std::size_t i = 0; i < text_length; ++i) {
    const char c = text[i];
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    const int value = hal::hex_digit(c);
    if (value < 0) return 0;
    if (high < 0) {
      high = value;
    } else {
      if (digits / 2 >= capacity) return 0;
      key[digits / 2] = static_cast<std::uint8_t>(high * 16 + value);
      high = -1;
    }
    ++digits;
  }
  return high < 0 ? digits / 2 : 0;
}

}  // namespace psocal::mcu
