// Replays fuzz inputs without libFuzzer: every file named on the command line, or found in a
// directory named there, goes through the target's LLVMFuzzerTestOneInput once. Built with
// the ordinary host compiler, so `make test` replays the corpus and the regression inputs.
#include "fuzz_support.hpp"

#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include <unistd.h>

namespace {

// --expect-violation: an open finding's input must still break its invariant. A broken
// invariant aborts; this handler turns that abort into success (the message is printed
// already), and replaying every input without one is the failure.
extern "C" void violation_seen(int) { _exit(0); }

bool replay(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  std::vector<std::uint8_t> data(bytes.begin(), bytes.end());
  LLVMFuzzerTestOneInput(data.data(), data.size());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t replayed = 0;
  int first = 1;
  const bool expect_violation = argc > 1 && std::strcmp(argv[1], "--expect-violation") == 0;
  if (expect_violation) {
    std::signal(SIGABRT, violation_seen);
    first = 2;
  }
  for (int i = first; i < argc; ++i) {
    const std::filesystem::path path(argv[i]);
    std::vector<std::filesystem::path> files;
    if (std::filesystem::is_directory(path)) {
      for (const auto& entry : std::filesystem::directory_iterator(path)) {
        if (entry.is_regular_file()) files.push_back(entry.path());
      }
      std::sort(files.begin(), files.end());
    } else {
      files.push_back(path);
    }
    for (const auto& file : files) {
      if (!replay(file)) {
        std::cerr << "cannot read " << file << "\n";
        return 2;
      }
      ++replayed;
    }
  }
  std::cout << replayed << " inputs replayed, every invariant held\n";
  if (expect_violation) return 1;
  return replayed > 0 ? 0 : 2;
}
