// The seed's 12-position schedule (section 3, Table 1) as specific-force directions.
//
// Each entry is the unit vector, in the sensor frame, that points up in that pose (the
// specific force of a resting sensor points up). Six poses put one axis along gravity, where
// |f|^2 is most sensitive to k_ii and f0_i; six put gravity at 45 or 135 degrees in the x-y,
// x-z and y-z planes, where it is most sensitive to the cross terms k_ij.
#pragma once

#include "psocal/types.hpp"

#include <array>
#include <cstddef>

namespace psocal {

constexpr std::size_t kSchedulePoses = 12;

/// The twelve up-directions, in the order of Table 1.
template <typename Scalar>
std::array<Vec3<Scalar>, kSchedulePoses> twelve_position_schedule() {
  const Scalar h = Scalar(0.70710678118654752440);
  return {{Vec3<Scalar>(0, 0, 1), Vec3<Scalar>(1, 0, 0), Vec3<Scalar>(0, 0, -1),
           Vec3<Scalar>(0, -1, 0), Vec3<Scalar>(-1, 0, 0), Vec3<Scalar>(0, 1, 0),
           Vec3<Scalar>(h, h, 0), Vec3<Scalar>(-h, h, 0), Vec3<Scalar>(h, 0, h),
           Vec3<Scalar>(-h, 0, h), Vec3<Scalar>(0, h, h), Vec3<Scalar>(0, -h, h)}};
}

/// What an operator is asked to do for schedule pose i (< kSchedulePoses), e.g. "z axis up".
constexpr const char* schedule_pose_name(std::size_t i) {
  constexpr const char* kNames[kSchedulePoses] = {"z axis up",
                                                  "x axis up",
                                                  "z axis down",
                                                  "y axis down",
                                                  "x axis down",
                                                  "y axis up",
                                                  "x and y up at 45 deg",
                                                  "y up, x down at 45 deg",
                                                  "x and z up at 45 deg",
                                                  "z up, x down at 45 deg",
                                                  "y and z up at 45 deg",
                                                  "z up, y down at 45 deg"};
  return i < kSchedulePoses ? kNames[i] : "unknown pose";
}

}  // namespace psocal
