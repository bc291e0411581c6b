// psocal-frontend-log: writes the pulse frames of a simulated front-end as a candump -l log,
// for canplayer to replay onto a real (or virtual) CAN bus. The sensor is the paper's Table 2
// accelerometer; the motion is the twelve-position schedule in order: a dwell at each pose,
// a slerp turn between poses. Faults for the rig: dropped and swapped frames.
#include "psocal/model.hpp"
#include "psocal/protocol/codec.hpp"
#include "psocal/schedule.hpp"
#include "pulse_accumulator.hpp"

#include <CLI/CLI.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <vector>

namespace {

using namespace psocal;

ForwardModel<double> table2_sensor() {
  ForwardModel<double> m;
  m.Ka << 5.6392e5, -2.3575e2, -6.9285e2, -2.8895e2, 5.6698e5, -2.6772e2, 4.2258e2, -4.4782e2,
      5.6779e5;
  m.Da << -3.0832e3, 1.1723e4, 6.0155e3;
  return m;
}

struct Generator {
  ForwardModel<double> sensor = table2_sensor();
  double gate_s = 0.01;
  testing::PulseAccumulator accumulator;
  std::uint32_t sequence = 0;
  std::vector<protocol::Frame> frames;
  std::uint8_t node = 0;

  void gate(const Eigen::Vector3d& up) {
    const Eigen::Vector3d rate = predict(sensor, Vec3<double>(up.normalized()));
    protocol::PulseFrame p;
    accumulator.gate(rate, gate_s, p.counts);
    p.sequence = static_cast<std::uint16_t>(sequence++ & 0x3FF);
    frames.push_back(protocol::encode(p, node));
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"Writes a simulated front-end's pulse frames as a candump -l log"};
  int node = 0;
  std::string interface = "vcan0";
  std::string out_path = "-";
  double dwell_s = 3.0;
  double turn_s = 1.0;
  int poses = 12;
  int drop_every = 0;
  int swap_every = 0;
  double scale_change = 0.0;
  double log_gap_ms = 1.0;
  double gate_s = Generator{}.gate_s;
  cli.add_option("-n,--node", node, "unit node id")->check(CLI::Range(0, 15));
  cli.add_option("-i,--interface", interface, "interface name written in the log");
  cli.add_option("-o,--out", out_path, "log file ('-': stdout)");
  cli.add_option("--dwell", dwell_s, "seconds at each pose")->capture_default_str();
  cli.add_option("--turn", turn_s, "seconds of each turn")->capture_default_str();
  cli.add_option("--poses", poses, "schedule poses to visit")->check(CLI::Range(1, 12));
  cli.add_option("--drop-every", drop_every, "leave out every Nth frame (lost frames)");
  cli.add_option("--swap-every", swap_every, "swap every Nth frame with the next (reordering)");
  cli.add_option("--scale-change", scale_change, "relative change of the x scale factor (ageing)");
  cli.add_option("--gate", gate_s, "seconds of each pulse frame's gate interval")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1.0));
  cli.add_option("--log-gap", log_gap_ms,
                 "milliseconds between frames' timestamps in the log (canplayer's pace)")
      ->capture_default_str();
  CLI11_PARSE(cli, argc, argv);

  Generator g;
  g.node = static_cast<std::uint8_t>(node);
  g.gate_s = gate_s;
  g.sensor.Ka(0, 0) *= 1.0 + scale_change;
  const auto schedule = twelve_position_schedule<double>();
  const int dwell_gates = static_cast<int>(std::lround(dwell_s / g.gate_s));
  const int turn_gates = static_cast<int>(std::lround(turn_s / g.gate_s));
  Eigen::Vector3d up = schedule[0];
  for (int k = 0; k < dwell_gates; ++k) g.gate(up);
  for (int i = 1; i <= poses; ++i) {
    // After the last pose, a turn to a non-schedule attitude ends its dwell.
    const Eigen::Vector3d target = i < poses
                                       ? Eigen::Vector3d(schedule[static_cast<std::size_t>(i)])
                                       : Eigen::Vector3d(0.3, 0.2, 1.0).normalized();
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(up, target);
    for (int k = 1; k <= turn_gates; ++k) {
      g.gate(Eigen::Quaterniond::Identity().slerp(static_cast<double>(k) / turn_gates, q) * up);
    }
    up = target;
    if (i < poses) {
      for (int k = 0; k < dwell_gates; ++k) g.gate(up);
    }
  }
  for (int k = 0; k < 50; ++k) g.gate(up);

  std::vector<protocol::Frame> frames = g.frames;
  if (swap_every > 0) {
    for (std::size_t i = static_cast<std::size_t>(swap_every); i + 1 < frames.size();
         i += static_cast<std::size_t>(swap_every)) {
      std::swap(frames[i], frames[i + 1]);
    }
  }
  std::FILE* out = out_path == "-" ? stdout : std::fopen(out_path.c_str(), "w");
  if (out == nullptr) {
    std::perror(out_path.c_str());
    return 2;
  }
  double t = 1700000000.0;
  for (std::size_t i = 0; i < frames.size(); ++i, t += log_gap_ms * 1e-3) {
    if (drop_every > 0 && (i + 1) % static_cast<std::size_t>(drop_every) == 0) continue;
    std::fprintf(out, "(%.6f) %s %03X#", t, interface.c_str(), frames[i].id);
    for (int b = 0; b < frames[i].length; ++b) std::fprintf(out, "%02X", frames[i].data[b]);
    std::fprintf(out, "\n");
  }
  if (out != stdout) std::fclose(out);
  return 0;
}
