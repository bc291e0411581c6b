// A fresh directory under the system temp dir for one test, removed with its contents after.
#pragma once

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

namespace psocal::test {

class TemporaryDirectory {
 public:
  /// Creates the directory; on failure path() is empty and error() says why.
  TemporaryDirectory() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "psocal-linux-test-XXXXXX").string();
    if (::mkdtemp(pattern.data()) != nullptr) {
      path_ = pattern;
    } else {
      error_ = std::strerror(errno);
    }
  }
  ~TemporaryDirectory() {
    if (path_.empty()) return;
    std::error_code ignored;
    // A test may have made the directory read-only; its entries cannot be removed until it
    // is writable again.
    std::filesystem::permissions(path_, std::filesystem::perms::owner_all,
                                 std::filesystem::perm_options::add, ignored);
    std::filesystem::remove_all(path_, ignored);
  }
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const std::string& error() const { return error_; }

 private:
  std::filesystem::path path_;
  std::string error_;
};

}  // namespace psocal::test
