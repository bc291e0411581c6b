// A scripted fixture (a turntable, or an operator following the unit's guidance): it listens
// to the unit's status frames and, once it has held a pose for the dwell time, turns the
// sensor to the schedule pose the unit asks for next, at a constant angular rate.
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/hal/clock.hpp"
#include "psocal/sim/backends/front_end.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <optional>

namespace psocal::sim {

struct FixtureConfig {
  std::uint8_t node_id = 0;  ///< The unit whose status is followed.
  double dwell_s = 3.0;      ///< Time held still at each pose, > 0.
  double rate_deg_s = 90.0;  ///< Turn rate between poses, > 0.
};

class PoseFixture {
 public:
  /// Throws std::invalid_argument for a non-positive dwell or rate.
  PoseFixture(hal::CanLink& link, const hal::Clock& clock, SimFrontEnd& sensor,
              const FixtureConfig& config);

  /// Reads the bus, then holds still or moves the sensor one step along its turn.
  void tick();
  /// True while turning.
  bool moving() const { return turn_.has_value(); }
  /// Turns started; only grows.
  std::uint32_t turns() const { return turns_; }
  /// The schedule pose of the latest turn, or nullopt before the first.
  std::optional<std::uint8_t> target_pose() const { return target_pose_; }

 private:
  struct Turn {
    Eigen::Quaterniond rotation;  // from the start direction to the target
    Vec3<double> start;
    std::uint64_t start_us;
    std::uint64_t duration_us;
  };
  void read_bus();

  hal::CanLink& link_;
  const hal::Clock& clock_;
  SimFrontEnd& sensor_;
  FixtureConfig config_;
  std::optional<Turn> turn_;
  std::uint64_t still_since_us_;
  bool unit_collecting_ = false;
  std::uint8_t asked_pose_ = 0xFF;
  std::optional<std::uint8_t> target_pose_;
  std::uint32_t turns_ = 0;
};

}  // namespace psocal::sim
