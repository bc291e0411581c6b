// Recorded count streams read back as the core's CountSamples: whitespace- or comma-separated
// columns (time, x, y, z) and candump -l logs of psocal pulse frames.
#pragma once

#include "psocal/count_sample.hpp"
#include "psocal/status.hpp"

#include <cstdint>
#include <istream>
#include <stdexcept>
#include <string>
#include <vector>

namespace psocal::sim {

/// A recording that cannot be read, with the psocal status that names the reason.
class RecordingError : public std::runtime_error {
 public:
  RecordingError(Status status, const std::string& what)
      : std::runtime_error(what), status_(status) {}
  Status status() const { return status_; }

 private:
  Status status_;
};

/// Which column of a line holds what: indices of time, x, y and z (0-based).
struct ColumnMap {
  int time = 0;
  int x = 1;
  int y = 2;
  int z = 3;
  int columns = 4;  ///< Columns a data line must have at least.
};

/// Parses a mapping such as "t,x,y,z" or "t,_,z,y,x": one name per column in file order,
/// "t" (or "time"), "x", "y", "z" exactly once each, "_" for a column to ignore.
/// kInvalidArgument on anything else.
ColumnMap parse_column_map(const std::string& mapping);

struct Recording {
  std::string format;                ///< "columns" or "candump".
  std::vector<double> time_s;        ///< Time stamp of each sample, increasing.
  std::vector<CountSample> samples;  ///< Counts, the nominal gate interval, gap-aware sequence.
  double gate_seconds = 0.0;         ///< Median time step between consecutive samples.
  std::size_t gaps = 0;              ///< Sequence jumps (lost samples) in the recording.
  std::size_t lines = 0;             ///< Lines read.
};

/// Reads `time x y z` lines (whitespace and/or commas). Empty lines, lines starting with '#'
/// and, before the first data line, header lines that are not numbers are skipped. Counts
/// are rounded to whole numbers. The gate interval is the median time step; each sample's
/// sequence advances by its time step in whole gates (at least one), so a lost sample leaves a
/// gap and time-stamp jitter does not. RecordingError: kInvalidArgument for a malformed line,
/// time that does not increase, counts beyond 32 bits or no samples; kNonFiniteInput for NaN
/// or infinity. Messages name the line.
Recording read_columns(std::istream& in, const ColumnMap& map = {});

/// Reads a candump -l log: lines "(seconds) interface id#hexdata". Frames other than the pulse
/// frames of `node` are ignored; pulse frames are decoded with psocal::protocol::decode. The
/// 10-bit sequence is unwrapped (with the time stamps, for losses longer than 1024 gates) and
/// the gate interval is the median time step per sequence step. RecordingError as for
/// read_columns, and kInvalidArgument for a pulse frame that does not decode.
Recording read_candump(std::istream& in, std::uint8_t node);

/// Opens `path` and reads it as a candump log when its first data line starts with '(',
/// otherwise as columns. kInvalidArgument when the file cannot be opened.
Recording read_recording(const std::string& path, const ColumnMap& map, std::uint8_t node);

}  // namespace psocal::sim
