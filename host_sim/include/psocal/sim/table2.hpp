// The seed paper's Table 2 scenario: its true sensor and nominal data sheet.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/model.hpp"

namespace psocal::sim {

/// Table 2's true values: Ka in pulses per second per g, Da in pulses per second.
inline ForwardModel<double> table2_truth() {
  ForwardModel<double> m;
  m.Ka << 5.6392e5, -2.3575e2, -6.9285e2,  //
      -2.8895e2, 5.6698e5, -2.6772e2,      //
      4.2258e2, -4.4782e2, 5.6779e5;
  m.Da << -3.0832e3, 1.1723e4, 6.0155e3;
  return m;
}

/// What a data sheet would say of that sensor: 5.6e5 pulses/s per g, +-15 %, no bias known.
inline NominalSensor<double> table2_nominal() {
  NominalSensor<double> n;
  n.scale.setConstant(5.6e5);
  n.zero_g.setZero();
  n.scale_tolerance = 0.15;
  n.cross_axis_bound = 0.05;
  n.bias_bound = 0.1;
  n.gravity = 1.0;
  return n;
}

/// The Table 2 data sheet in another scalar type (float for the MCU's configuration).
template <typename Scalar>
NominalSensor<Scalar> table2_nominal_as() {
  const NominalSensor<double> d = table2_nominal();
  NominalSensor<Scalar> n;
  n.scale = d.scale.template cast<Scalar>();
  n.zero_g = d.zero_g.template cast<Scalar>();
  n.scale_tolerance = static_cast<Scalar>(d.scale_tolerance);
  n.cross_axis_bound = static_cast<Scalar>(d.cross_axis_bound);
  n.bias_bound = static_cast<Scalar>(d.bias_bound);
  n.gravity = static_cast<Scalar>(d.gravity);
  return n;
}

}  // namespace psocal::sim
