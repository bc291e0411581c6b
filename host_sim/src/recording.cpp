#include "psocal/sim/recording.hpp"

#include "psocal/protocol/codec.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>

namespace psocal::sim {
namespace {

[[noreturn]] void fail(Status status, std::size_t line, const std::string& what) {
  throw RecordingError(status, "line " + std::to_string(line) + ": " + what);
}

// What separates a line's fields: any white space (a vertical tab too), commas, semicolons.
bool is_separator(char c) {
  return std::isspace(static_cast<unsigned char>(c)) != 0 || c == ',' || c == ';';
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> tokens;
  std::string token;
  for (char c : line) {
    if (is_separator(c)) {
      if (!token.empty()) tokens.push_back(token);
      token.clear();
    } else {
      token.push_back(c);
    }
  }
  if (!token.empty()) tokens.push_back(token);
  return tokens;
}

bool parse_number(const std::string& token, double& value) {
  errno = 0;
  char* end = nullptr;
  value = std::strtod(token.c_str(), &end);
  return end != token.c_str() && *end == '\0';
}

// Blank lines, comments, and lines of nothing but separators carry no sample.
bool skippable(const std::string& line) {
  // The same separators as split(): a line skipped here is never one of no fields there.
  const auto first = std::find_if_not(line.begin(), line.end(), is_separator);
  return first == line.end() || *first == '#';
}

// Longest line read; a longer one is an error, not an allocation that grows with the input.
constexpr std::size_t kMaxLineBytes = 4096;

// std::getline with a bound: false at the end of the input; throws on a line too long.
bool read_line(std::istream& in, std::string& line, std::size_t number) {
  line.clear();
  char c;
  bool any = false;
  while (in.get(c)) {
    any = true;
    if (c == '\n') return true;
    if (line.size() == kMaxLineBytes) {
      fail(Status::kInvalidArgument, number,
           "longer than " + std::to_string(kMaxLineBytes) + " bytes");
    }
    line.push_back(c);
  }
  return any;
}

// Whole gates in a time step, as a sequence advance: at least 1, and refused beyond what a
// 32-bit sequence can count (a time stamp of 1e300 would otherwise be an undefined cast).
std::uint32_t gates_in(double gates, std::size_t line) {
  if (!(gates <= static_cast<double>(std::numeric_limits<std::int32_t>::max()))) {
    fail(Status::kInvalidArgument, line, "time step of more than 2^31 gates");
  }
  return gates > 1.0 ? static_cast<std::uint32_t>(gates) : 1u;
}

std::int32_t to_count(double value, std::size_t line) {
  if (!std::isfinite(value)) fail(Status::kNonFiniteInput, line, "count is not finite");
  const double rounded = std::round(value);
  if (rounded < static_cast<double>(std::numeric_limits<std::int32_t>::min()) ||
      rounded > static_cast<double>(std::numeric_limits<std::int32_t>::max())) {
    fail(Status::kInvalidArgument, line, "count beyond 32 bits");
  }
  return static_cast<std::int32_t>(rounded);
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

std::uint32_t to_interval_us(double seconds) {
  const double us = std::round(seconds * 1e6);
  if (!(us >= 1.0 && us <= 4.0e9)) {
    throw RecordingError(Status::kInvalidArgument, "gate interval out of range");
  }
  return static_cast<std::uint32_t>(us);
}

// Sequence numbers from time stamps: each step advances by its length in whole gates (at
// least one), so a lost sample leaves a gap while jitter of the time stamps does not.
void assign_sequence_from_time(Recording& r, const std::vector<std::size_t>& lines) {
  std::vector<double> steps;
  for (std::size_t i = 1; i < r.time_s.size(); ++i) steps.push_back(r.time_s[i] - r.time_s[i - 1]);
  r.gate_seconds = steps.empty() ? 1.0 : median(steps);
  const std::uint32_t interval = to_interval_us(r.gate_seconds);
  std::uint32_t sequence = 0;
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    if (i > 0) {
      const std::uint32_t advance = gates_in(std::round(steps[i - 1] / r.gate_seconds), lines[i]);
      if (advance > 1) ++r.gaps;
      sequence += advance;
    }
    r.samples[i].sequence = sequence;
    r.samples[i].interval_us = interval;
  }
}

void require_samples(const Recording& r) {
  if (r.samples.empty()) throw RecordingError(Status::kInvalidArgument, "no samples in recording");
}

}  // namespace

ColumnMap parse_column_map(const std::string& mapping) {
  ColumnMap map{-1, -1, -1, -1, 0};
  std::string name;
  const std::string text = mapping + ",";
  for (char c : text) {
    if (c != ',') {
      if (!std::isspace(static_cast<unsigned char>(c))) name.push_back(c);
      continue;
    }
    int* slot = nullptr;
    if (name == "t" || name == "time") slot = &map.time;
    else if (name == "x") slot = &map.x;
    else if (name == "y") slot = &map.y;
    else if (name == "z") slot = &map.z;
    else if (name != "_") {
      throw RecordingError(Status::kInvalidArgument, "column map: unknown column '" + name + "'");
    }
    if (slot) {
      if (*slot >= 0) {
        throw RecordingError(Status::kInvalidArgument, "column map: '" + name + "' twice");
      }
      *slot = map.columns;
    }
    ++map.columns;
    name.clear();
  }
  if (map.time < 0 || map.x < 0 || map.y < 0 || map.z < 0) {
    throw RecordingError(Status::kInvalidArgument, "column map needs t, x, y and z");
  }
  return map;
}

Recording read_columns(std::istream& in, const ColumnMap& map) {
  Recording r;
  r.format = "columns";
  std::vector<std::size_t> sample_lines;
  std::string line;
  while (read_line(in, line, r.lines + 1)) {
    ++r.lines;
    if (skippable(line)) continue;
    const std::vector<std::string> tokens = split(line);
    double first = 0.0;
    if (r.samples.empty() && !parse_number(tokens.front(), first)) continue;  // a header
    if (tokens.size() < static_cast<std::size_t>(map.columns)) {
      fail(Status::kInvalidArgument, r.lines,
           "expected " + std::to_string(map.columns) + " columns, found " +
               std::to_string(tokens.size()));
    }
    double values[4] = {};
    const int index[4] = {map.time, map.x, map.y, map.z};
    for (int k = 0; k < 4; ++k) {
      const std::string& token = tokens[static_cast<std::size_t>(index[k])];
      if (!parse_number(token, values[k])) {
        fail(Status::kInvalidArgument, r.lines, "not a number: '" + token + "'");
      }
    }
    if (!std::isfinite(values[0])) fail(Status::kNonFiniteInput, r.lines, "time is not finite");
    if (!r.time_s.empty() && !(values[0] > r.time_s.back())) {
      fail(Status::kInvalidArgument, r.lines, "time does not increase");
    }
    CountSample s;
    for (int axis = 0; axis < 3; ++axis) s.counts[axis] = to_count(values[axis + 1], r.lines);
    r.time_s.push_back(values[0]);
    r.samples.push_back(s);
    sample_lines.push_back(r.lines);
  }
  if (in.bad()) throw RecordingError(Status::kInvalidArgument, "read error");
  require_samples(r);
  assign_sequence_from_time(r, sample_lines);
  return r;
}

Recording read_candump(std::istream& in, std::uint8_t node) {
  namespace protocol = psocal::protocol;
  Recording r;
  r.format = "candump";
  std::vector<std::uint16_t> wire_sequence;
  std::vector<std::size_t> sample_lines;
  std::string line;
  while (read_line(in, line, r.lines + 1)) {
    ++r.lines;
    if (skippable(line)) continue;
    const std::vector<std::string> tokens = split(line);
    const std::string& stamp = tokens.front();
    double time = 0.0;
    if (tokens.size() < 3 || stamp.size() < 3 || stamp.front() != '(' || stamp.back() != ')' ||
        !parse_number(stamp.substr(1, stamp.size() - 2), time)) {
      fail(Status::kInvalidArgument, r.lines, "not a candump -l line");
    }
    const std::string& frame_text = tokens[2];
    const std::size_t hash = frame_text.find('#');
    if (hash == std::string::npos || hash == 0) {
      fail(Status::kInvalidArgument, r.lines, "no identifier#data");
    }
    const std::string id_text = frame_text.substr(0, hash);
    const std::string data_text = frame_text.substr(hash + 1);
    // Extended identifiers, remote requests and CAN FD frames are never psocal frames.
    if (id_text.size() > 3 || data_text.empty() || data_text[0] == 'R' || data_text[0] == '#') {
      continue;
    }
    char* end = nullptr;
    const unsigned long id = std::strtoul(id_text.c_str(), &end, 16);
    if (*end != '\0') fail(Status::kInvalidArgument, r.lines, "bad identifier '" + id_text + "'");
    if (protocol::function_of(static_cast<std::uint32_t>(id)) !=
            static_cast<std::uint8_t>(protocol::Function::kPulse) ||
        protocol::node_of(static_cast<std::uint32_t>(id)) != node) {
      continue;
    }
    protocol::Frame frame;
    frame.id = static_cast<std::uint32_t>(id);
    if (data_text.size() % 2 != 0 || data_text.size() > 16) {
      fail(Status::kInvalidArgument, r.lines, "bad data '" + data_text + "'");
    }
    frame.length = static_cast<std::uint8_t>(data_text.size() / 2);
    for (std::size_t b = 0; b < frame.length; ++b) {
      const std::string byte = data_text.substr(2 * b, 2);
      const unsigned long value = std::strtoul(byte.c_str(), &end, 16);
      if (*end != '\0') fail(Status::kInvalidArgument, r.lines, "bad data '" + data_text + "'");
      frame.data[b] = static_cast<std::uint8_t>(value);
    }
    protocol::PulseFrame pulse;
    if (protocol::decode(frame, pulse) != protocol::DecodeError::kOk) {
      fail(Status::kInvalidArgument, r.lines, "pulse frame does not decode");
    }
    if (!std::isfinite(time)) fail(Status::kNonFiniteInput, r.lines, "time is not finite");
    if (!r.time_s.empty() && !(time > r.time_s.back())) {
      fail(Status::kInvalidArgument, r.lines, "time does not increase");
    }
    CountSample s;
    for (int axis = 0; axis < 3; ++axis) s.counts[axis] = pulse.counts[axis];
    r.time_s.push_back(time);
    r.samples.push_back(s);
    wire_sequence.push_back(pulse.sequence);
    sample_lines.push_back(r.lines);
  }
  if (in.bad()) throw RecordingError(Status::kInvalidArgument, "read error");
  require_samples(r);

  // The gate from the frames that follow their predecessor directly.
  constexpr std::uint32_t kWrap = 1024;
  std::vector<std::uint32_t> advance(r.samples.size(), 0);
  std::vector<double> gate_steps;
  for (std::size_t i = 1; i < r.samples.size(); ++i) {
    advance[i] = (wire_sequence[i] + kWrap - wire_sequence[i - 1]) % kWrap;
    if (advance[i] == 1) gate_steps.push_back(r.time_s[i] - r.time_s[i - 1]);
  }
  r.gate_seconds = gate_steps.empty() ? 1.0 : median(gate_steps);
  const std::uint32_t interval = to_interval_us(r.gate_seconds);
  std::uint32_t sequence = wire_sequence.front();
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    if (i > 0) {
      // A repeated sequence (advance 0) is a whole wrap lost or a duplicate; the time says which.
      const double gates = (r.time_s[i] - r.time_s[i - 1]) / r.gate_seconds;
      const double wraps = std::round((gates - advance[i]) / kWrap);
      const std::uint32_t whole_wraps =
          wraps > 0.0 ? gates_in(wraps * kWrap, sample_lines[i]) / kWrap : 0u;
      std::uint32_t step = advance[i] + kWrap * whole_wraps;
      if (step == 0) step = kWrap;
      if (step > 1) ++r.gaps;
      sequence += step;
    }
    r.samples[i].sequence = sequence;
    r.samples[i].interval_us = interval;
  }
  return r;
}

Recording read_recording(const std::string& path, const ColumnMap& map, std::uint8_t node) {
  std::ifstream in(path);
  if (!in) throw RecordingError(Status::kInvalidArgument, "cannot open " + path);
  std::string line;
  bool candump = false;
  for (std::size_t number = 1; read_line(in, line, number); ++number) {
    if (skippable(line)) continue;
    candump = line[line.find_first_not_of(" \t")] == '(';
    break;
  }
  in.clear();
  in.seekg(0);
  return candump ? read_candump(in, node) : read_columns(in, map);
}

}  // namespace psocal::sim
