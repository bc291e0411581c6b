// The device key file: the key as hexadecimal text (whitespace ignored), 1..64 bytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace psocal::linux_board {

/// Reads and decodes the key; false with `error` set when the file is unreadable or not hex.
bool read_key_file(const std::string& path, std::vector<std::uint8_t>& key, std::string& error);

}  // namespace psocal::linux_board
