// Optional: all twelve parameters in a fixture's frame.
//
// The modulus observation fixes nine numbers; the remaining three are the rotation between
// the canonical frame and any other. When every pose was taken at a known orientation of a
// fixture (a rotary table, a machined cube), that rotation is Wahba's problem: the rotation R
// minimising sum_j |R f_j - g u_j|^2 between the calibrated specific forces f_j (canonical
// frame) and the fixture's up-directions u_j. The reported uncertainty adds the fixture's
// stated precision to the calibration's own.
#pragma once

#include "psocal/quality.hpp"

namespace psocal {

template <typename Scalar>
struct FixtureAlignment {
  Mat3<Scalar> rotation = Mat3<Scalar>::Identity();  ///< Canonical frame to fixture frame.
  InverseModel<Scalar> inverse{};                    ///< K, f0 in the fixture frame (all twelve).
  ForwardModel<Scalar> forward{};                    ///< Ka, Da in the fixture frame.
  InverseModel<Scalar> sigma_inverse{};              ///< 1-sigma of every entry of K and f0.
  ForwardModel<Scalar> sigma_forward{};              ///< 1-sigma of every entry of Ka and Da.
  Scalar rms_angle_rad = Scalar(0);                  ///< RMS angle between R f_j and u_j.
};

/// Aligns a canonical `result` (with its `quality`) to the fixture directions `fixture_up`,
/// one unit up-vector per pose of `problem`, in the same order, each known to
/// `fixture_sigma_rad` (1-sigma, per axis). kInvalidArgument when the counts differ or the
/// precision is negative; kBadState for an unusable result; kDegeneratePoses when the
/// directions do not fix a rotation (all parallel).
template <typename Scalar>
Status align_to_fixture(const CalibrationProblem<Scalar>& problem,
                        const CalibrationResult<Scalar>& result,
                        const QualityReport<Scalar>& quality, Span<Vec3<Scalar>> fixture_up,
                        Scalar fixture_sigma_rad, FixtureAlignment<Scalar>& out);

}  // namespace psocal
