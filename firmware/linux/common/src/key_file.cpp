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
  struct stat st {};
  Text text;
  bool ok = ::fstat(fd, &st) == 0;
  if (!ok) {
    error = "cannot stat key file " + path;
  } else if (!S_ISREG(st.st_mode)) {
    error = "key file " + path + " is not a regular file";
    ok = false;
  } else if (st.st_uid != ::geteuid()) {
    error = "key file " + path + " is not owned by the user reading it";
    ok = false;
  } else if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    error = "key file " + path + " is accessible to group or others (chmod 600)";
    ok = false;
  } else {
    for (;;) {
      const ssize_t n = ::read(fd, text.bytes + text.length, sizeof text.bytes - text.length);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        error = "cannot read key file " + path;
        ok = false;
      }
      if (n <= 0) break;
      text.length += static_cast<std::size_t>(n);
      if (text.length == sizeof text.bytes) {
        error = "key file " + path + " is too long";
        ok = false;
        break;
      }
    }
  }
  ::close(fd);
  if (!ok) return false;

  std::uint8_t bytes[kMaxKeyBytes];
  std::size_t count = 0;
  int high = -1;
  for (std::size_t i = 0; i < text.length && ok; ++i) {
    const char c = text.bytes[i];
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    const int v = hal::hex_digit(c);
    if (v < 0 || (high < 0 && count == kMaxKeyBytes)) {
      ok = false;
    } else if (high < 0) {
      high = v;
    } else {
      bytes[count++] = static_cast<std::uint8_t>(high * 16 + v);
      high = -1;
    }
  }
  if (ok && (high >= 0 || count < kMinKeyBytes)) ok = false;
  if (ok) {
    wipe_key(key);
    key.reserve(count);  // one allocation: no reallocation leaves a copy behind
    key.assign(bytes, bytes + count);
  } else {
    error = "key file " + path + " must hold 16..64 bytes as pairs of hex digits";
  }
  wipe(bytes, sizeof bytes);
  return ok;
}

}  // namespace psocal::linux_board
