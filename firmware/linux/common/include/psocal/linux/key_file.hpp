// The device key file: the key as hexadecimal text (whitespace ignored), 16..64 bytes, in a
// regular file owned by the user reading it and readable by nobody else (mode 0600 or 0400,
// as systemd's LoadCredential= leaves it).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace psocal::linux_board {

constexpr std::size_t kMinKeyBytes = 16;  ///< 128 bits: no shorter key is accepted.
constexpr std::size_t kMaxKeyBytes = 64;

/// Reads and decodes the key; false with `error` set when the file is unreadable, not a
/// regular file, not owned by the effective user, group- or world-accessible, not hex, or
/// not 16..64 bytes. Every intermediate copy is wiped; the caller wipes `key` (wipe_key).
bool read_key_file(const std::string& path, std::vector<std::uint8_t>& key, std::string& error);

/// Overwrites the key bytes in a way the compiler may not drop, then empties the vector.
void wipe_key(std::vector<std::uint8_t>& key);

}  // namespace psocal::linux_board
