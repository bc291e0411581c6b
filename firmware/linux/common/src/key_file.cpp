#include "psocal/linux/key_file.hpp"
#include "psocal/hal/hex_digit.hpp"

#include <cctype>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace psocal::linux_board {
namespace {

constexpr std::size_t kMaxFileBytes = 1024;  // hex of 64 bytes with generous whitespace

void wipe(void* data, std::size_t length) {
  volatile unsigned char* p = static_cast<volatile unsigned char*>(data);
  for (std::size_t i = 0; i < length; ++i) p[i] = 0;
}

// Holds the file's text on the stack and wipes it whatever way the reader leaves.
struct Text {
  char bytes[kMaxFileBytes];
  std::size_t length = 0;
  ~Text() { wipe(bytes, sizeof bytes); }
};

// The file's own checks: a regular file, of the user reading it, closed to group and others.
bool check_file(int fd, const std::string& path, std::string& error) {
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    error = "cannot stat key file " + path;
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    error = "key file " + path + " is not a regular file";
    return false;
  }
  if (st.st_uid != ::geteuid()) {
    error = "key file " + path + " is not owned by the user reading it";
    return false;
  }
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    error = "key file " + path + " is accessible to group or others (chmod 600)";
    return false;
  }
  return true;
}

// Reads the whole file into `text`; false, with `error`, on a read error or a file too long.
bool read_text(int fd, const std::string& path, Text& text, std::string& error) {
  for (;;) {
    const ssize_t n = ::read(fd, text.bytes + text.length, sizeof text.bytes - text.length);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      error = "cannot read key file " + path;
      return false;
    }
    if (n == 0) return true;
    text.length += static_cast<std::size_t>(n);
    if (text.length == sizeof text.bytes) {
      error = "key file " + path + " is too long";
      return false;
    }
  }
}

// Decodes pairs of hex digits (whitespace anywhere is skipped) into `bytes`: false for any other
// character, an odd number of digits, or fewer than kMinKeyBytes or more than kMaxKeyBytes.
bool parse_hex(const Text& text, std::uint8_t (&bytes)[kMaxKeyBytes], std::size_t& count) {
  count = 0;
  int high = -1;
  for (std::size_t i = 0; i < text.length; ++i) {
    const char c = text.bytes[i];
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    const int v = hal::hex_digit(c);
    if (v < 0 || (high < 0 && count == kMaxKeyBytes)) return false;
    if (high < 0) {
      high = v;
    } else {
      bytes[count++] = static_cast<std::uint8_t>(high * 16 + v);
      high = -1;
    }
  }
  return high < 0 && count >= kMinKeyBytes;
}

}  // namespace

void wipe_key(std::vector<std::uint8_t>& key) {
  wipe(key.data(), key.size());
  key.clear();
}

bool read_key_file(const std::string& path, std::vector<std::uint8_t>& key, std::string& error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) {
    error = "cannot read key file " + path + ": " + std::strerror(errno);
    return false;
  }
  Text text;
  const bool read = check_file(fd, path, error) && read_text(fd, path, text, error);
  ::close(fd);
  if (!read) return false;

  std::uint8_t bytes[kMaxKeyBytes];
  std::size_t count = 0;
  const bool ok = parse_hex(text, bytes, count);
  if (ok) {
    wipe_key(key);
    key.reserve(count);  // one allocation: no reallocation leaves a copy behind
    key.assign(bytes, bytes + count);
  } else {
    error = "key file " + path + " must hold 16..64 bytes as pairs of hex digits";
  }
  wipe(bytes, sizeof bytes);  // a partly decoded key too
  return ok;
}

}  // namespace psocal::linux_board
