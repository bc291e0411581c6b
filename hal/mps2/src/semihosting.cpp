#include "psocal/hal/mps2/semihosting.hpp"
#include "psocal/hal/mps2/semihosting_call.h"

#include <cstring>

namespace psocal::hal::mps2::semihosting {
namespace {

enum Operation : std::uint32_t {
  kOpen = 0x01,
  kClose = 0x02,
  kWrite0 = 0x04,
  kWrite = 0x05,
  kRead = 0x06,
  kSeek = 0x0A,
  kLength = 0x0C,
  kCommandLine = 0x15,
  kExitExtended = 0x20,
};

constexpr std::uint32_t kApplicationExit = 0x20026;

std::uint32_t call(std::uint32_t operation, const void* argument) {
  return psocal_semihosting_call(operation, argument);
}

std::uint32_t word(const void* pointer) {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(pointer));
}

}  // namespace

int open(const char* path, OpenMode mode) {
  const std::uint32_t block[3] = {word(path), static_cast<std::uint32_t>(mode),
                                  static_cast<std::uint32_t>(std::strlen(path))};
  return static_cast<int>(call(kOpen, block));
}

void close(int handle) {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(handle)};
  (void)call(kClose, block);
}

std::size_t read(int handle, void* data, std::size_t length) {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle), word(data),
                                  static_cast<std::uint32_t>(length)};
  const std::uint32_t left = call(kRead, block);  // bytes NOT read
  return left > length ? 0 : length - left;
}

std::size_t write(int handle, const void* data, std::size_t length) {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle), word(data),
                                  static_cast<std::uint32_t>(length)};
  const std::uint32_t left = call(kWrite, block);  // bytes NOT written
  return left > length ? 0 : length - left;
}

bool seek(int handle, std::uint32_t offset) {
  const std::uint32_t block[2] = {static_cast<std::uint32_t>(handle), offset};
  return call(kSeek, block) == 0;
}

long length(int handle) {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(handle)};
  return static_cast<long>(static_cast<std::int32_t>(call(kLength, block)));
}

bool command_line(char* buffer, std::size_t capacity) {
  std::uint32_t block[2] = {word(buffer), static_cast<std::uint32_t>(capacity)};
  if (capacity == 0 || call(kCommandLine, block) != 0) return false;
  buffer[block[1] < capacity ? block[1] : capacity - 1] = '\0';
  return true;
}

void write0(const char* text) { (void)call(kWrite0, text); }

void exit(int status) {
  const std::uint32_t block[2] = {kApplicationExit, static_cast<std::uint32_t>(status)};
  for (;;) (void)call(kExitExtended, block);
}

}  // namespace psocal::hal::mps2::semihosting
