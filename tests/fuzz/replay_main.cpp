// Replays fuzz inputs without libFuzzer: every file named on the command line, or found in a
// directory named there, goes through the target's LLVMFuzzerTestOneInput once. Built with
// the ordinary host compiler, so `make test` replays the corpus and the regression inputs.
//   psocal-fuzz-replay-<target> [--expect-violation] [--mutate N [--seed S]] FILE|DIR...
// --mutate N then runs N mutants of those inputs (tests/fuzz/mutator.hpp), the same ones for
// a seed; a mutant that breaks an invariant is written to mutant-<seed>.bin first.
#include "fuzz_support.hpp"
#include "mutator.hpp"

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

namespace {

// --expect-violation: an open finding's input must still break its invariant. A broken
// invariant aborts; this handler turns that abort into success (the message is printed
// already), and replaying every input without one is the failure.
extern "C" void violation_seen(int) { _exit(0); }

// The mutant running, for the abort handler to save (this tool's only mutable global).
const std::vector<std::uint8_t>* running_mutant = nullptr;
char mutant_path[64] = "mutant.bin";

extern "C" void save_mutant(int) {
  if (running_mutant != nullptr) {
    const int fd = open(mutant_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      (void)!write(fd, running_mutant->data(), running_mutant->size());
      close(fd);
    }
    static const char kSaved[] = "the failing mutant is saved in the working directory\n";
    (void)!write(2, kSaved, sizeof kSaved - 1);
  }
  std::signal(SIGABRT, SIG_DFL);
  std::abort();
}

bool read_file(const std::filesystem::path& file, std::vector<std::uint8_t>& out) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

void run(const std::vector<std::uint8_t>& data) {
  LLVMFuzzerTestOneInput(data.data(), data.size());
}

/// `count` mutants of `inputs`; a quarter of them mutate the mutant before (a short chain).
void run_mutants(const std::vector<std::vector<std::uint8_t>>& inputs, long count,
                 std::uint64_t seed) {
  std::size_t largest = 0;
  for (const auto& input : inputs) largest = std::max(largest, input.size());
  psocal::fuzz::Mutator mutator(seed, std::max<std::size_t>(4096, largest));
  std::snprintf(mutant_path, sizeof mutant_path, "mutant-%llu.bin",
                static_cast<unsigned long long>(seed));
  std::signal(SIGABRT, save_mutant);
  std::vector<std::uint8_t> mutant;
  for (long i = 0; i < count; ++i) {
    const auto& other = inputs[mutator.below(inputs.size())];
    const bool chain = !mutant.empty() && mutator.below(4) == 0;
    mutant = mutator.mutate(chain ? mutant : inputs[mutator.below(inputs.size())], other);
    running_mutant = &mutant;
    run(mutant);
  }
  running_mutant = nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  int first = 1;
  const bool expect_violation = argc > 1 && std::strcmp(argv[1], "--expect-violation") == 0;
  if (expect_violation) {
    std::signal(SIGABRT, violation_seen);
    first = 2;
  }
  long mutants = 0;
  std::uint64_t seed = 1;
  if (first + 1 < argc && std::strcmp(argv[first], "--mutate") == 0) {
    mutants = std::atol(argv[first + 1]);
    first += 2;
    if (first + 1 < argc && std::strcmp(argv[first], "--seed") == 0) {
      seed = std::strtoull(argv[first + 1], nullptr, 10);
      first += 2;
    }
  }
  std::vector<std::vector<std::uint8_t>> inputs;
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
      inputs.emplace_back();
      if (!read_file(file, inputs.back())) {
        std::cerr << "cannot read " << file << "\n";
        return 2;
      }
      run(inputs.back());
    }
  }
  if (mutants > 0 && !inputs.empty()) run_mutants(inputs, mutants, seed);
  std::cout << inputs.size() << " inputs replayed";
  if (mutants > 0) std::cout << ", " << mutants << " mutants of them run (seed " << seed << ")";
  std::cout << ", every invariant held\n";
  if (expect_violation) return 1;
  return inputs.empty() ? 2 : 0;
}
