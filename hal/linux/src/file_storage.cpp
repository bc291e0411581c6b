#include "psocal/hal/linux/file_storage.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace psocal::hal {
namespace {

// Closes a descriptor on every path out of a function.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const { return fd_; }
  /// Closes now and reports whether close succeeded (it can report a deferred write error).
  bool close_checked() {
    const int fd = fd_;
    fd_ = -1;
    return ::close(fd) == 0;
  }

 private:
  int fd_;
};

bool write_all(int fd, const std::uint8_t* data, std::size_t length) {
  while (length > 0) {
    const ssize_t n = ::write(fd, data, length);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += n;
    length -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

FileStorage::FileStorage(std::string directory, std::size_t slot_size, std::string name)
    : directory_(std::move(directory)), name_(std::move(name)), slot_size_(slot_size) {}

std::string FileStorage::slot_path(std::size_t slot) const {
  return directory_ + "/" + name_ + std::to_string(slot) + ".bin";
}

Result FileStorage::read(std::size_t slot, std::uint8_t* data, std::size_t length) {
  if (slot >= kStorageSlots || length > slot_size_) return Result::kInvalidArgument;
  std::memset(data, 0xFF, length);
  FileDescriptor fd(::open(slot_path(slot).c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) {
    if (errno != ENOENT) return Result::kIoError;
    // A slot never written is erased, but a missing directory is storage that is not there:
    // reading it as erased would make a unit whose storage is gone look never calibrated.
    struct stat directory_status {};
    const bool directory_exists =
        ::stat(directory_.c_str(), &directory_status) == 0 && S_ISDIR(directory_status.st_mode);
    return directory_exists ? Result::kOk : Result::kIoError;
  }
  std::size_t done = 0;
  while (done < length) {
    const ssize_t n = ::read(fd.get(), data + done, length - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Result::kIoError;
    }
    if (n == 0) break;  // short file: the rest stays erased
    done += static_cast<std::size_t>(n);
  }
  return Result::kOk;
}

Result FileStorage::write_now(std::size_t slot, const std::uint8_t* data, std::size_t length) {
  if (slot >= kStorageSlots || length > slot_size_) return Result::kInvalidArgument;
  std::vector<std::uint8_t> image(slot_size_, 0xFF);
  std::memcpy(image.data(), data, length);

  const std::string final_path = slot_path(slot);
  const std::string temp_path = final_path + ".tmp";
  {
    FileDescriptor fd(::open(temp_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600));
    if (fd.get() < 0) return Result::kIoError;
    if (!write_all(fd.get(), image.data(), image.size()) || ::fsync(fd.get()) != 0 ||
        !fd.close_checked()) {
      ::unlink(temp_path.c_str());
      return Result::kIoError;
    }
  }
  if (::rename(temp_path.c_str(), final_path.c_str()) != 0) {
    ::unlink(temp_path.c_str());
    return Result::kIoError;
  }
  // The rename is durable only once the directory entry is.
  FileDescriptor dir(::open(directory_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (dir.get() < 0 || ::fsync(dir.get()) != 0) return Result::kIoError;
  return Result::kOk;
}

}  // namespace psocal::hal
