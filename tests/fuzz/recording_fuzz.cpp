// The column recording reader: any text, with a column mapping from the first line. It either
// refuses with a RecordingError (or the mapping with its own), or returns finite samples with
// increasing time, a positive gate and a growing sequence. Any other exception is a finding.
#include "fuzz_support.hpp"

#include "recording_checks.hpp"

#include <cmath>
#include <sstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t newline = text.find('\n');
  psocal::sim::ColumnMap map;
  std::string body = text;
  if (newline != std::string::npos && newline < 40 && text.rfind("map ", 0) == 0) {
    try {
      map = psocal::sim::parse_column_map(text.substr(4, newline - 4));
    } catch (const psocal::sim::RecordingError&) {
      return 0;
    }
    body = text.substr(newline + 1);
  }
  std::istringstream in(body);
  try {
    psocal::fuzz::check_recording(psocal::sim::read_columns(in, map));
  } catch (const psocal::sim::RecordingError&) {
    // refused, with a status and the line: fine
  }
  return 0;
}
