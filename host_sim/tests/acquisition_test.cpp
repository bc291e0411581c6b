// Continuous streams through the acquisition chain: the simulated sensor is recovered, lost
// samples are gaps, candump logs decode, and bad recordings fail with the right status.
#include "psocal/sim/acquisition.hpp"
#include "psocal/gauge.hpp"
#include "psocal/protocol/codec.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/recording.hpp"
#include "psocal/sim/recording_analysis.hpp"
#include "psocal/sim/stream.hpp"
#include "psocal/sim/table2.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <vector>

namespace psocal::sim {
namespace {

std::vector<Vec3<double>> schedule() {
  const auto s = twelve_position_schedule<double>();
  return {s.begin(), s.end()};
}

AcquisitionSettings pulse_settings() {
  AcquisitionSettings s;
  s.nominal = table2_nominal();
  s.sample_kind = SampleKind::kAccumulated;
  return s;
}

// The stream as psocal-sim stream writes it, read back as a file would be.
Recording through_file(const Stream& stream, const StreamConfig& config) {
  std::stringstream file;
  write_stream(stream, config, file);
  return read_columns(file);
}

StreamConfig pulse_stream() {
  StreamConfig c;
  c.kind = SampleKind::kAccumulated;
  c.truth = table2_truth();
  return c;
}

// Every canonical parameter within `k` of its reported 1-sigma of the canonical truth.
void expect_within_sigma(const AcquisitionReport& r, const ForwardModel<double>& truth, double k) {
  ForwardModel<double> canonical;
  ASSERT_EQ(canonicalise(truth, canonical), Status::kOk);
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      EXPECT_LE(std::abs(r.result.forward.Ka(i, j) - canonical.Ka(i, j)),
                k * r.quality.sigma_forward.Ka(i, j))
          << "Ka(" << i << "," << j << ")";
    }
    EXPECT_LE(std::abs(r.result.forward.Da(i) - canonical.Da(i)), k * r.quality.sigma_forward.Da(i))
        << "Da(" << i << ")";
  }
}

TEST(Acquisition, StreamRoundTripRecoversTheSensorWithinFiveSigma) {
  StreamConfig config = pulse_stream();
  config.pose_error_rad = 2.0 * 3.14159265358979323846 / 180.0;
  const Stream stream = generate_stream(config, schedule(), 7);
  const Recording recording = through_file(stream, config);
  EXPECT_EQ(recording.samples.size(), stream.samples.size());
  EXPECT_NEAR(recording.gate_seconds, config.gate_seconds, 1e-9);
  EXPECT_EQ(recording.gaps, 0u);

  const AcquisitionReport r = acquire_and_calibrate(recording, pulse_settings());
  ASSERT_EQ(r.status, Status::kOk) << r.error;
  EXPECT_EQ(r.intervals.size(), 12u);
  EXPECT_EQ(r.poses.size(), 12u);
  EXPECT_EQ(r.covered, 12u);
  EXPECT_TRUE(r.quality.pass()) << verdict_name(r.quality.failures);
  expect_within_sigma(r, config.truth, 5.0);
  // Each interval lies inside the dwell it came from, give or take the last gates of the turn
  // (slow enough, at the end of a turn, for the window to be static already).
  for (std::size_t i = 0; i < r.intervals.size(); ++i) {
    EXPECT_GE(r.intervals[i].start_s, stream.poses[i].start_s - 3 * config.gate_seconds);
    EXPECT_LE(r.intervals[i].end_s, stream.poses[i].end_s + 1e-9);
  }
}

TEST(Acquisition, AdcStreamRepeatedAndShuffledMergesToTwelvePoses) {
  StreamConfig config;
  config.kind = SampleKind::kLevel;
  config.truth = adc_example_truth();
  config.repeat = 2;
  config.shuffle = true;
  const Stream stream = generate_stream(config, schedule(), 3);
  AcquisitionSettings settings;
  settings.nominal.scale.setConstant(4000.0);
  settings.nominal.zero_g.setConstant(32768.0);
  settings.sample_kind = SampleKind::kLevel;
  const AcquisitionReport r = acquire_and_calibrate(through_file(stream, config), settings);
  ASSERT_EQ(r.status, Status::kOk) << r.error;
  EXPECT_EQ(r.intervals.size(), 24u);
  EXPECT_EQ(r.poses.size(), 12u);
  EXPECT_TRUE(r.quality.pass()) << verdict_name(r.quality.failures);
  expect_within_sigma(r, config.truth, 5.0);
}

TEST(Acquisition, DroppedSamplesAreGapsAndTheCalibrationStillPasses) {
  StreamConfig config = pulse_stream();
  config.drop_probability = 0.003;
  config.dwell_seconds = 8.0;
  const Stream stream = generate_stream(config, schedule(), 11);
  ASSERT_GT(stream.dropped, 5u);
  const Recording recording = through_file(stream, config);
  // Nearly every drop is a gap of its own (two adjacent drops make one).
  EXPECT_GT(recording.gaps, stream.dropped * 9 / 10);
  EXPECT_LE(recording.gaps, stream.dropped);
  // The sequence skips exactly the lost gates.
  const CountSample& last = recording.samples.back();
  EXPECT_EQ(last.sequence + 1, recording.samples.size() + stream.dropped);

  const AcquisitionReport r = acquire_and_calibrate(recording, pulse_settings());
  ASSERT_EQ(r.status, Status::kOk) << r.error;
  EXPECT_GT(r.gaps, 0u);
  EXPECT_EQ(r.poses.size(), 12u);
  EXPECT_TRUE(r.quality.pass()) << verdict_name(r.quality.failures);
  expect_within_sigma(r, config.truth, 5.0);
}

std::string candump_line(double time, const protocol::Frame& f) {
  char line[96];
  int n = std::snprintf(line, sizeof line, "(%.6f) vcan0 %03X#", time, f.id);
  for (int b = 0; b < f.length; ++b)
    n += std::snprintf(line + n, sizeof line - n, "%02X", f.data[b]);
  return line;
}

TEST(Acquisition, CandumpLogDecodesPulseFramesOfOneNodeAndUnwrapsTheSequence) {
  std::ostringstream log;
  log << "# a comment\n";
  const double t0 = 1700000000.0;
  std::vector<std::int32_t> x_sent;
  for (int k = 0; k < 1100; ++k) {
    if (k == 500) continue;  // lost on the bus
    protocol::PulseFrame p;
    p.counts[0] = 1000 + k;
    p.counts[1] = -2000 - k;
    p.counts[2] = 131071;
    p.sequence = static_cast<std::uint16_t>((1020 + k) % 1024);
    log << candump_line(t0 + 0.01 * k + (k % 3) * 1e-5, protocol::encode(p, 3)) << "\n";
    x_sent.push_back(p.counts[0]);
    // Another node's pulses and this node's heartbeat are not this stream.
    log << candump_line(t0 + 0.01 * k + 0.002, protocol::encode(p, 4)) << "\n";
    if (k % 100 == 0) {
      log << candump_line(t0 + 0.01 * k + 0.004, protocol::encode(protocol::HeartbeatFrame{}, 3))
          << "\n";
    }
  }
  std::istringstream in(log.str());
  const Recording r = read_candump(in, 3);
  EXPECT_EQ(r.format, "candump");
  ASSERT_EQ(r.samples.size(), x_sent.size());
  EXPECT_NEAR(r.gate_seconds, 0.01, 1e-4);
  EXPECT_EQ(r.gaps, 1u);
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    ASSERT_EQ(r.samples[i].counts[0], x_sent[i]);
    EXPECT_EQ(r.samples[i].counts[2], 131071);
    EXPECT_NEAR(r.samples[i].interval_us, 10000.0, 20.0);  // the median step, jitter and all
  }
  // Through the 1023 -> 0 wrap without a gap, one gap where frame 500 was lost.
  EXPECT_EQ(r.samples[10].sequence, r.samples[0].sequence + 10);
  EXPECT_EQ(r.samples[500].sequence, r.samples[499].sequence + 2);
  EXPECT_EQ(r.samples.back().sequence, r.samples[0].sequence + 1099);
}

TEST(Acquisition, SimulatedCandumpLogCalibrates) {
  const StreamConfig config = pulse_stream();
  const Stream stream = generate_stream(config, schedule(), 5);
  std::ostringstream log;
  std::uint32_t gate = 0;
  for (const StreamSample& s : stream.samples) {
    protocol::PulseFrame p;
    for (int axis = 0; axis < 3; ++axis) p.counts[axis] = static_cast<std::int32_t>(s.counts(axis));
    p.sequence = static_cast<std::uint16_t>(gate++ % 1024);
    log << candump_line(1700000000.0 + s.time_s, protocol::encode(p, 0)) << "\n";
  }
  std::istringstream in(log.str());
  const AcquisitionReport r = acquire_and_calibrate(read_candump(in, 0), pulse_settings());
  ASSERT_EQ(r.status, Status::kOk) << r.error;
  EXPECT_EQ(r.poses.size(), 12u);
  EXPECT_TRUE(r.quality.pass());
  expect_within_sigma(r, config.truth, 5.0);
}

Status status_of_reading(const std::string& text) {
  std::istringstream in(text);
  try {
    read_columns(in);
  } catch (const RecordingError& e) {
    return e.status();
  }
  return Status::kOk;
}

TEST(Acquisition, MalformedRecordingsNameTheLineAndTheStatus) {
  EXPECT_EQ(status_of_reading("time x y z\n0 1 2 3\n0.01, 1, 2, 3\n"), Status::kOk);
  EXPECT_EQ(status_of_reading("0 1 2 3\n0.01 1 2 oops\n"), Status::kInvalidArgument);
  EXPECT_EQ(status_of_reading("0 1 2 3\n0.01 1 2\n"), Status::kInvalidArgument);
  EXPECT_EQ(status_of_reading("0 1 2 3\n0.01 1 nan 3\n"), Status::kNonFiniteInput);
  EXPECT_EQ(status_of_reading("0 1 2 3\n0 1 2 3\n"), Status::kInvalidArgument);  // time stalls
  EXPECT_EQ(status_of_reading("# nothing\n"), Status::kInvalidArgument);
  // Lines of separators only are skipped like empty lines (found by the recording fuzz target).
  EXPECT_EQ(status_of_reading(";;\n0 1 2 3\n , ,\n0.01 1 2 3\n"), Status::kOk);
  // So are lines of other white space (a vertical tab, a form feed), in either reader.
  EXPECT_EQ(status_of_reading("\v\n0 1 2 3\n\f;\n0.01 1 2 3\n"), Status::kOk);
  EXPECT_EQ(status_of_reading(",,,\n"), Status::kInvalidArgument);  // no samples
  // A time step of more gates than the 32-bit sequence counts is refused, not wrapped
  // (found by the recording fuzz target: the sequence went backwards).
  EXPECT_EQ(status_of_reading("0 1 2 3\n0.01 1 2 3\n0.02 1 2 3\n1e30 1 2 3\n"),
            Status::kInvalidArgument);
  std::istringstream in("0 1 2 3\n0.01 1 2 3\n\n0.02 1 2 x\n");
  try {
    read_columns(in);
    FAIL() << "no error";
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find("line 4"), std::string::npos) << e.what();
  }
  std::istringstream dump("(1.0) vcan0 100#00\n");
  EXPECT_THROW(read_candump(dump, 0), RecordingError);  // a pulse frame must be 8 bytes
}

// Input that used to crash or overflow: a line of separators only, a time stamp so large its
// gate count does not fit a 32-bit sequence, a line without end.
TEST(Acquisition, SeparatorLinesHugeTimesAndEndlessLinesAreErrorsNotCrashes) {
  EXPECT_EQ(status_of_reading(",,;\n0 1 2 3\n ; , \n0.01 1 2 3\n0.02 1 2 3\n"), Status::kOk);
  EXPECT_EQ(status_of_reading("0 1 2 3\n0.01 1 2 3\n1e300 1 2 3\n"), Status::kInvalidArgument);
  EXPECT_EQ(status_of_reading("0 1 2 3\n0.01 1 2 3\n" + std::string(100000, '7') + "\n"),
            Status::kInvalidArgument);
  EXPECT_EQ(status_of_reading("0 1 2 3\n" + std::string(5000, ' ') + "0.01 1 2 3\n"),
            Status::kInvalidArgument)
      << "the bound counts every byte of the line";
  std::istringstream dump(
      "(0.00) vcan0 100#0000000000000000\n"
      "(0.01) vcan0 100#0000000000000000\n"
      "(1e300) vcan0 100#0000000000000000\n");
  try {
    read_candump(dump, 0);
    FAIL() << "no error";
  } catch (const RecordingError& e) {
    EXPECT_EQ(e.status(), Status::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  std::istringstream separators("(0.00) vcan0 100#0000000000000000\n,;,\n");
  EXPECT_NO_THROW(read_candump(separators, 0));
  std::istringstream vertical_tab("(0.00) vcan0 100#0000000000000000\n\v\n");
  EXPECT_NO_THROW(read_candump(vertical_tab, 0));
}

TEST(Acquisition, ColumnMapsPickAndReorderColumns) {
  const ColumnMap map = parse_column_map("t,_,z,y,x");
  std::istringstream in("0 9 3 2 1\n0.5 9 6 5 4\n");
  const Recording r = read_columns(in, map);
  ASSERT_EQ(r.samples.size(), 2u);
  EXPECT_EQ(r.samples[1].counts[0], 4);
  EXPECT_EQ(r.samples[1].counts[2], 6);
  EXPECT_THROW(parse_column_map("t,x,y"), RecordingError);
  EXPECT_THROW(parse_column_map("t,x,x,z"), RecordingError);
  EXPECT_THROW(parse_column_map("t,x,y,w"), RecordingError);
}

TEST(Acquisition, TooFewOrCoplanarPosesAreRefused) {
  StreamConfig config = pulse_stream();
  const std::vector<Vec3<double>> all = schedule();
  const std::vector<Vec3<double>> three(all.begin(), all.begin() + 3);
  AcquisitionReport r = acquire_and_calibrate(
      through_file(generate_stream(config, three, 1), config), pulse_settings());
  EXPECT_EQ(r.status, Status::kTooFewPoses);
  EXPECT_EQ(r.poses.size(), 3u);

  // Ten distinct directions, all in the x-y plane: z is never observed.
  std::vector<Vec3<double>> flat;
  for (int k = 0; k < 10; ++k) {
    const double a = k * 2.0 * 3.14159265358979323846 / 10.0;
    flat.emplace_back(std::cos(a), std::sin(a), 0.0);
  }
  r = acquire_and_calibrate(through_file(generate_stream(config, flat, 1), config),
                            pulse_settings());
  EXPECT_EQ(r.poses.size(), 10u);
  EXPECT_EQ(r.status, Status::kDegeneratePoses);
}

// The recording analysis on simulated ADC streams (three shuffled passes of the schedule,
// 100 ug white noise), plain and with an offset drawn afresh for every pose taken: noise
// between intervals, which no model term explains and block averaging inside an interval
// cannot see.
RecordingAnalysis analyse_adc_stream(double between_counts) {
  StreamConfig config;
  config.kind = SampleKind::kLevel;
  config.truth = adc_example_truth();
  config.repeat = 3;
  config.shuffle = true;
  config.pose_error_rad = 2.0 * 3.14159265358979323846 / 180.0;
  Stream stream = generate_stream(config, schedule(), 4);
  std::mt19937_64 rng(99);
  std::normal_distribution<double> offset(0.0, between_counts);
  for (const StreamPose& pose : stream.poses) {
    const Vec3<double> o(offset(rng), offset(rng), offset(rng));
    for (StreamSample& sample : stream.samples) {
      if (sample.time_s >= pose.start_s - 0.5 && sample.time_s <= pose.end_s + 0.5) {
        sample.counts += o;
      }
    }
  }
  AcquisitionSettings settings;
  settings.nominal.scale.setConstant(4000.0);
  settings.nominal.zero_g.setConstant(32768.0);
  settings.nominal.bias_bound = 0.25;
  settings.sample_kind = SampleKind::kLevel;
  const Recording recording = through_file(stream, config);
  const AcquisitionReport report = acquire_and_calibrate(recording, settings);
  EXPECT_EQ(report.status, Status::kOk) << report.error;
  return analyse_recording(recording, report, settings);
}

double chi2_per_dof(const RecordingAnalysis& a, const ModelFit& f, double chi2) {
  return chi2 / (static_cast<double>(a.intervals.size()) - f.parameters);
}

TEST(RecordingAnalysis, WhiteNoiseExplainsTheResidualAndTheLinearModelIsChosen) {
  const RecordingAnalysis a = analyse_adc_stream(0.0);
  ASSERT_GE(a.intervals.size(), 30u);
  ASSERT_EQ(a.models.size(), 6u);
  const ModelFit& linear = a.models.front();
  EXPECT_EQ(a.models[a.chosen_bic].terms, kLinear);
  EXPECT_EQ(a.models[a.chosen_held_out].terms, kLinear);
  EXPECT_GT(chi2_per_dof(a, linear, linear.chi2_white), 0.5);
  EXPECT_LT(chi2_per_dof(a, linear, linear.chi2_white), 1.7);
  EXPECT_LT(a.block_expected_ug, 1.3 * a.white_expected_ug);
  EXPECT_LT(a.between_ug, a.white_expected_ug);
  // Honest and white agree when the noise is white.
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(linear.f0_sigma_honest_ug(i), 1.5 * linear.f0_sigma_white_ug(i)) << i;
  }
  // The swarm finds no better minimum than the polish from the linear fit.
  for (const ModelFit& f : a.models) EXPECT_GE(f.swarm_cost, 0.999 * f.lm_cost) << f.terms;
}

TEST(RecordingAnalysis, NoiseBetweenIntervalsIsMeasuredFromRepeatsAndTheSigmaFollowsIt) {
  // 0.5 counts of 4000 per g: 125 ug per axis, so about 125 ug on the norm.
  const RecordingAnalysis a = analyse_adc_stream(0.5);
  const ModelFit& linear = a.models.front();
  EXPECT_GT(a.between_ug, 70.0);
  EXPECT_LT(a.between_ug, 190.0);
  EXPECT_GT(chi2_per_dof(a, linear, linear.chi2_white), 20.0);
  EXPECT_GT(chi2_per_dof(a, linear, linear.chi2_total), 0.5);
  EXPECT_LT(chi2_per_dof(a, linear, linear.chi2_total), 1.7);
  EXPECT_EQ(a.models[a.chosen_bic].terms, kLinear);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(linear.f0_sigma_honest_ug(i), 3.0 * linear.f0_sigma_white_ug(i)) << i;
  }
}

}  // namespace
}  // namespace psocal::sim
