// ARM semihosting (BKPT 0xAB): the debugger's (here QEMU's) host services the board uses as
// stand-ins for what the emulated machine lacks: the flash image file, the entropy source,
// the boot arguments, a console. Every call traps to the host and returns; none may be made
// from an interrupt handler.
#pragma once

#include <cstddef>
#include <cstdint>

namespace psocal::hal::mps2::semihosting {

/// fopen() modes as semihosting numbers them.
enum class OpenMode : std::uint32_t { kReadBinary = 1, kReadWriteBinary = 3, kCreateBinary = 7 };

/// A host file handle, or -1 when the open failed.
int open(const char* path, OpenMode mode);
void close(int handle);
/// Bytes read (or written); fewer than asked on end of file or error.
std::size_t read(int handle, void* data, std::size_t length);
std::size_t write(int handle, const void* data, std::size_t length);
bool seek(int handle, std::uint32_t offset);
/// The file's length, -1 on error.
long length(int handle);
/// The command line QEMU was given with -semihosting-config arg=...: false when none.
bool command_line(char* buffer, std::size_t capacity);
/// Writes a NUL-terminated string to the host's console.
void write0(const char* text);
/// Ends the emulation with `status` as the emulator's exit status.
[[noreturn]] void exit(int status);

}  // namespace psocal::hal::mps2::semihosting
