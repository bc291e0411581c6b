#include "psocal/sim/backends/pose_fixture.hpp"

#include "psocal/protocol/codec.hpp"
#include "psocal/protocol/hal_frames.hpp"
#include "psocal/schedule.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace psocal::sim {

PoseFixture::PoseFixture(hal::CanLink& link, const hal::Clock& clock, SimFrontEnd& sensor,
                         const FixtureConfig& config)
    : link_(link),
      clock_(clock),
      sensor_(sensor),
      config_(config),
      still_since_us_(clock.now_us()) {
  if (!(config.dwell_s > 0.0) || !(config.rate_deg_s > 0.0)) {
    throw std::invalid_argument("dwell and turn rate must be > 0");
  }
}

void PoseFixture::read_bus() {
  hal::CanFrame frame;
  while (link_.receive(frame)) {
    const protocol::Frame f = protocol::to_protocol(frame);
    protocol::StatusFrame status;
    if (protocol::node_of(f.id) == config_.node_id &&
        protocol::decode(f, status) == protocol::DecodeError::kOk) {
      unit_collecting_ = status.state == protocol::UnitState::kCollecting;
      asked_pose_ = status.next_pose;
    }
    protocol::HeartbeatFrame heartbeat;
    if (protocol::node_of(f.id) == config_.node_id &&
        protocol::decode(f, heartbeat) == protocol::DecodeError::kOk) {
      unit_collecting_ = false;  // heartbeats only come when no calibration runs
    }
  }
}

void PoseFixture::tick() {
  read_bus();
  const std::uint64_t now = clock_.now_us();
  if (turn_) {
    const double t = std::min(
        1.0, static_cast<double>(now - turn_->start_us) / static_cast<double>(turn_->duration_us));
    const Eigen::Quaterniond q = Eigen::Quaterniond::Identity().slerp(t, turn_->rotation);
    sensor_.set_up(q * turn_->start);
    if (t >= 1.0) {
      turn_.reset();
      still_since_us_ = now;
    }
    return;
  }
  if (!unit_collecting_ || asked_pose_ >= kSchedulePoses) return;
  if (static_cast<double>(now - still_since_us_) < config_.dwell_s * 1e6) return;
  const Vec3<double> target = twelve_position_schedule<double>()[asked_pose_];
  const Vec3<double> start = sensor_.up();
  const double angle = std::acos(std::clamp(start.dot(target), -1.0, 1.0));
  if (angle < 1e-6) return;  // already there: the unit has not taken this pose yet
  Turn turn;
  turn.rotation = Eigen::Quaterniond::FromTwoVectors(start, target);
  turn.start = start;
  turn.start_us = now;
  const double seconds = angle * 180.0 / 3.14159265358979323846 / config_.rate_deg_s;
  turn.duration_us = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(seconds * 1e6));
  turn_ = turn;
  target_pose_ = asked_pose_;
  ++turns_;
}

}  // namespace psocal::sim
