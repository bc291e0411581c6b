#include "psocal/firmware/record_model.hpp"

#include <cmath>

namespace psocal::firmware {

template <typename Scalar>
CalibrationRecord record_of(const CalibrationResult<Scalar>& result,
                            const QualityReport<Scalar>& quality,
                            const TemperatureRange& temperatures) {
  CalibrationRecord r;
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      r.Ka[ka_index(i, j)] = static_cast<double>(result.forward.Ka(i, j));
      r.sigma_Ka[ka_index(i, j)] = static_cast<float>(quality.sigma_forward.Ka(i, j));
    }
    r.Da[i] = static_cast<double>(result.forward.Da(i));
    r.sigma_Da[i] = static_cast<float>(quality.sigma_forward.Da(i));
  }
  r.residual_rms_ug = static_cast<float>(quality.residual_rms_ug);
  r.condition = static_cast<float>(quality.condition);
  r.verdict = quality.failures;
  r.poses = static_cast<std::uint8_t>(quality.poses);
  r.temperature_min_c = temperatures.min_c;
  r.temperature_max_c = temperatures.max_c;
  return r;
}

template <typename Scalar>
ForwardModel<Scalar> forward_of(const double (&values)[kThermalParameters]) {
  ForwardModel<Scalar> forward;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      forward.Ka(i, j) = j < i ? Scalar(0) : static_cast<Scalar>(values[ka_index(i, j)]);
    }
    forward.Da(i) = static_cast<Scalar>(values[kRecordKaEntries + i]);
  }
  return forward;
}

template <typename Scalar>
ForwardModel<Scalar> forward_of(const CalibrationRecord& record) {
  double values[kThermalParameters];
  for (int k = 0; k < kRecordKaEntries; ++k) values[k] = record.Ka[k];
  for (int a = 0; a < 3; ++a) values[kRecordKaEntries + a] = record.Da[a];
  return forward_of<Scalar>(values);
}

template <typename Scalar>
Status inverse_of(const CalibrationRecord& record, InverseModel<Scalar>& out) {
  return to_inverse(forward_of<Scalar>(record), out);
}

// The tolerance is twice the swarm's search box (calibration_problem.cpp), so a polished
// result at the box's edge passes and a record for another sensor does not.
template <typename Scalar>
bool within_nominal(const CalibrationRecord& r, const NominalSensor<Scalar>& n) {
  const double tolerance = 2.0 * static_cast<double>(n.scale_tolerance);
  const double cross = 2.0 * static_cast<double>(n.cross_axis_bound);
  const double bias = 2.0 * static_cast<double>(n.bias_bound);
  bool inside = true;
  for (int a = 0; a < 3; ++a) {
    const double scale = static_cast<double>(n.scale(a));
    inside = inside && std::abs(r.Ka[ka_index(a, a)] / scale - 1.0) <= tolerance &&
             std::abs(r.Da[a] - static_cast<double>(n.zero_g(a))) <= bias * scale;
  }
  for (int k : {ka_index(0, 1), ka_index(0, 2), ka_index(1, 2)}) {
    inside = inside && std::abs(r.Ka[k]) <= cross * static_cast<double>(n.scale(ka_row(k)));
  }
  return inside;
}

#define PSOCAL_RECORD_MODEL(Scalar)                                                            \
  template CalibrationRecord record_of(const CalibrationResult<Scalar>&,                       \
                                       const QualityReport<Scalar>&, const TemperatureRange&); \
  template ForwardModel<Scalar> forward_of<Scalar>(const double(&)[kThermalParameters]);       \
  template ForwardModel<Scalar> forward_of<Scalar>(const CalibrationRecord&);                  \
  template Status inverse_of(const CalibrationRecord&, InverseModel<Scalar>&);                 \
  template bool within_nominal(const CalibrationRecord&, const NominalSensor<Scalar>&);
PSOCAL_RECORD_MODEL(float)
PSOCAL_RECORD_MODEL(double)
#undef PSOCAL_RECORD_MODEL

}  // namespace psocal::firmware
