// psocal-gpio-count: counts pulses on GPIO lines with psocald's own pulse source
// (GpiodPulseSource) until SIGTERM or SIGINT, then lets the open gates close and prints one
// JSON line: net counts per axis (up - down), gates, overruns and the source's counters.
#include "psocal/hal/gpiod/gpiod_pulse_source.hpp"

#include <CLI/CLI.hpp>

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <time.h>
#include <unistd.h>

namespace {

std::uint64_t monotonic_us() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1000000u +
         static_cast<std::uint64_t>(now.tv_nsec) / 1000u;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"count GPIO pulses with psocal's pulse source"};
  psocal::hal::GpioPulseConfig config;
  std::array<std::string, 6> names;  // x+ x- y+ y- z+ z-
  cli.add_option("--chip", config.chip, "GPIO chip (default: every chip)");
  cli.add_option("--x-up", names[0], "x+ line")->required();
  cli.add_option("--x-down", names[1], "x- line");
  cli.add_option("--y-up", names[2], "y+ line")->required();
  cli.add_option("--y-down", names[3], "y- line");
  cli.add_option("--z-up", names[4], "z+ line")->required();
  cli.add_option("--z-down", names[5], "z- line");
  cli.add_option("--gate-us", config.gate_us, "gate interval")->capture_default_str();
  std::string ready_file;
  cli.add_option("--ready-file", ready_file, "created once the lines are requested");
  CLI11_PARSE(cli, argc, argv);
  for (std::size_t a = 0; a < 3; ++a) {
    config.up[a].name = names[2 * a];
    config.down[a].name = names[2 * a + 1];
  }

  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigprocmask(SIG_BLOCK, &signals, nullptr);
  const int signal_fd = signalfd(-1, &signals, SFD_NONBLOCK | SFD_CLOEXEC);

  std::string error;
  auto source = psocal::hal::GpiodPulseSource::open(config, error);
  if (!source) {
    std::fprintf(stderr, "psocal-gpio-count: %s\n", error.c_str());
    return 2;
  }
  if (!ready_file.empty()) {
    if (FILE* f = std::fopen(ready_file.c_str(), "w")) std::fclose(f);
  }

  std::vector<pollfd> fds{{signal_fd, POLLIN, 0}};
  for (int fd : source->fds()) fds.push_back({fd, POLLIN, 0});
  std::array<long long, 3> net{0, 0, 0};
  unsigned gates = 0, overruns = 0, gaps = 0;
  std::uint32_t next_sequence = 0;
  std::uint64_t stop_at_us = 0;  // after a signal: let the open gates close
  for (;;) {
    ::poll(fds.data(), fds.size(), 1);
    if (stop_at_us == 0 && (fds[0].revents & POLLIN)) {
      stop_at_us = monotonic_us() + 3u * (config.gate_us + config.grace_us) + 20000u;
    }
    psocal::hal::PulseSample sample;
    for (;;) {
      const psocal::hal::PulseRead read = source->poll(sample);
      if (read == psocal::hal::PulseRead::kNone) break;
      if (read == psocal::hal::PulseRead::kOverrun) ++overruns;
      if (gates > 0 && sample.sequence != next_sequence) ++gaps;
      next_sequence = sample.sequence + 1;
      ++gates;
      for (std::size_t a = 0; a < 3; ++a) net[a] += sample.counts[a];
    }
    if (stop_at_us != 0 && monotonic_us() >= stop_at_us) break;
  }
  const psocal::hal::GpioPulseCounters& c = source->counters();
  std::printf(
      "{\"net\": [%lld, %lld, %lld], \"edges\": %llu, \"gates\": %u, \"overruns\": %u, "
      "\"gaps\": %u, \"late_edges\": %llu, \"buffer_full\": %u, \"dropped_gates\": %u}\n",
      net[0], net[1], net[2], static_cast<unsigned long long>(c.edges), gates, overruns, gaps,
      static_cast<unsigned long long>(c.late_edges), c.buffer_full, c.dropped_gates);
  return 0;
}
