// The candump -l reader: any text. A line that parses re-formats to a line that parses to the
// same frame; describing a parsed frame never fails; read_candump either refuses the log with
// a RecordingError or returns samples with increasing time, a positive gate and a
// sequence that only grows. Any other exception is a finding.
#include "fuzz_support.hpp"

#include "psocal/sim/backends/candump.hpp"
#include "recording_checks.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace {

void check_line(const std::string& line) {
  const auto parsed = psocal::sim::parse_candump_log_line(line);
  if (!parsed) return;
  const auto& f = parsed->frame;
  PSOCAL_FUZZ_CHECK(f.id <= 0x7FFu && f.length <= 8, "parsed a frame of a wrong shape");
  const std::uint64_t time_us = parsed->seconds * 1000000u + parsed->microseconds;
  if (parsed->seconds < 1000000000000u && parsed->seconds >= psocal::sim::kLogEpochSeconds &&
      !parsed->interface.empty() && parsed->interface.find(' ') == std::string::npos) {
    const std::string again = psocal::sim::candump_log_line(
        f, time_us - psocal::sim::kLogEpochSeconds * 1000000u, parsed->interface);
    const auto reparsed = psocal::sim::parse_candump_log_line(again);
    PSOCAL_FUZZ_CHECK(reparsed.has_value(), "a formatted line does not parse");
    PSOCAL_FUZZ_CHECK(reparsed->frame.id == f.id && reparsed->frame.length == f.length &&
                          std::memcmp(reparsed->frame.data, f.data, 8) == 0 &&
                          reparsed->seconds == parsed->seconds &&
                          reparsed->microseconds == parsed->microseconds,
                      "parse, format, parse changed the frame");
  }
  (void)psocal::sim::describe_frame(f);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t node = data[0] & 0x0Fu;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) check_line(line);
  std::istringstream in(text);
  try {
    psocal::fuzz::check_recording(psocal::sim::read_candump(in, node));
  } catch (const psocal::sim::RecordingError&) {
    // refused, with a status and the line: fine
  }
  return 0;
}
