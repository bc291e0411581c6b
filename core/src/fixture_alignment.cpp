#include "psocal/fixture_alignment.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>

namespace psocal {
namespace {

// The rotation taking the canonical specific forces onto the fixture's up-directions (Wahba,
// solved by SVD with the determinant forced to +1). Returns false when it is not unique.
template <typename Scalar>
bool wahba(const CalibrationProblem<Scalar>& problem, const NormalisedModel<Scalar>& m,
           Span<Vec3<Scalar>> up, Mat3<Scalar>& rotation) {
  Mat3<Scalar> B = Mat3<Scalar>::Zero();
  for (std::size_t j = 0; j < up.size; ++j) {
    B.noalias() += up[j] * (m.K * problem.normalised_pose(j) - m.f0).transpose();
  }
  const Eigen::JacobiSVD<Mat3<Scalar>, Eigen::NoQRPreconditioner> svd(
      B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3<Scalar>& s = svd.singularValues();
  if (!(s(1) > Scalar(1e-6) * s(0))) return false;
  Vec3<Scalar> d(Scalar(1), Scalar(1), (svd.matrixU() * svd.matrixV().transpose()).determinant());
  rotation = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  return true;
}

// The 24 reported numbers (K, f0, Ka, Da in the fixture frame) as a function of the nine
// canonical parameters and a small fixture rotation error phi.
template <typename Scalar>
bool fixture_parameters(const CalibrationProblem<Scalar>& problem, Span<Vec3<Scalar>> up,
                        const Vec<Scalar, 12>& x, Vec<Scalar, 24>& y) {
  const NormalisedModel<Scalar> m = unpack(Parameterization::kGaugeFixed9, x.data());
  Mat3<Scalar> R;
  if (!wahba(problem, m, up, R)) return false;
  const Vec3<Scalar> phi = x.template tail<3>();
  const Scalar angle = phi.norm();
  if (angle > Scalar(0)) R = Eigen::AngleAxis<Scalar>(angle, phi / angle).toRotationMatrix() * R;
  const InverseModel<Scalar> canonical = problem.to_physical(m);
  const InverseModel<Scalar> fixture{R * canonical.K, R * canonical.f0};
  ForwardModel<Scalar> forward;
  if (to_forward(fixture, forward) != Status::kOk) return false;
  for (int i = 0; i < 9; ++i) {
    y(i) = fixture.K(i / 3, i % 3);
    y(12 + i) = forward.Ka(i / 3, i % 3);
  }
  for (int i = 0; i < 3; ++i) {
    y(9 + i) = fixture.f0(i);
    y(21 + i) = forward.Da(i);
  }
  return true;
}

}  // namespace

template <typename Scalar>
Status align_to_fixture(const CalibrationProblem<Scalar>& problem,
                        const CalibrationResult<Scalar>& result,
                        const QualityReport<Scalar>& quality, Span<Vec3<Scalar>> fixture_up,
                        Scalar fixture_sigma_rad, FixtureAlignment<Scalar>& out) {
  if (fixture_up.size != problem.pose_count() || !(fixture_sigma_rad >= Scalar(0))) {
    return Status::kInvalidArgument;
  }
  if (result.status != Status::kOk || problem.pose_count() == 0) return Status::kBadState;
  if (!all_finite(quality.covariance)) return Status::kBadState;
  for (const Vec3<Scalar>& u : fixture_up) {
    if (!all_finite(u)) return Status::kNonFiniteInput;
  }
  Vec<Scalar, 12> x = Vec<Scalar, 12>::Zero();
  pack(Parameterization::kGaugeFixed9, result.normalised, x.data());
  Vec<Scalar, 24> y;
  if (!fixture_parameters(problem, fixture_up, x, y)) return Status::kDegeneratePoses;

  // Rotation uncertainty of Wahba's solution for vectors known to sigma (radians) each:
  // sigma^2 (sum_j (I - u_j u_j^T))^-1. The per-vector sigma is the fixture's precision
  // together with the residual scatter of the calibrated norms.
  Mat3<Scalar> spread = Mat3<Scalar>::Zero();
  Scalar angle_sq = Scalar(0);
  for (std::size_t j = 0; j < fixture_up.size; ++j) {
    const Vec3<Scalar> u = fixture_up[j].normalized();
    spread += Mat3<Scalar>::Identity() - u * u.transpose();
  }
  Mat3<Scalar> R;
  wahba(problem, result.normalised, fixture_up, R);
  for (std::size_t j = 0; j < fixture_up.size; ++j) {
    const Vec3<Scalar> f =
        R * (result.normalised.K * problem.normalised_pose(j) - result.normalised.f0);
    const Scalar c = f.normalized().dot(fixture_up[j].normalized());
    const Scalar a = std::acos(c > Scalar(1) ? Scalar(1) : (c < Scalar(-1) ? Scalar(-1) : c));
    angle_sq += a * a;
  }
  const Scalar residual_rad = quality.residual_rms_ug * Scalar(1e-6);
  const Scalar vector_var = fixture_sigma_rad * fixture_sigma_rad + residual_rad * residual_rad;
  Mat<Scalar, 12, 12> covariance = Mat<Scalar, 12, 12>::Zero();
  covariance.template topLeftCorner<9, 9>() = quality.covariance;
  covariance.template bottomRightCorner<3, 3>() = vector_var * spread.inverse();

  // Central differences of a closed-form map: cheap, and exact to the step's truncation.
  const Scalar h = std::cbrt(Eigen::NumTraits<Scalar>::epsilon());
  Mat<Scalar, 24, 12> G;
  for (int k = 0; k < 12; ++k) {
    Vec<Scalar, 12> plus = x, minus = x;
    plus(k) += h;
    minus(k) -= h;
    Vec<Scalar, 24> y_plus, y_minus;
    if (!fixture_parameters(problem, fixture_up, plus, y_plus) ||
        !fixture_parameters(problem, fixture_up, minus, y_minus)) {
      return Status::kDegeneratePoses;
    }
    G.col(k) = (y_plus - y_minus) / (Scalar(2) * h);
  }
  const Vec<Scalar, 24> sigma =
      (G * covariance * G.transpose()).diagonal().cwiseMax(Scalar(0)).cwiseSqrt();

  out.rotation = R;
  for (int i = 0; i < 9; ++i) {
    out.inverse.K(i / 3, i % 3) = y(i);
    out.forward.Ka(i / 3, i % 3) = y(12 + i);
    out.sigma_inverse.K(i / 3, i % 3) = sigma(i);
    out.sigma_forward.Ka(i / 3, i % 3) = sigma(12 + i);
  }
  for (int i = 0; i < 3; ++i) {
    out.inverse.f0(i) = y(9 + i);
    out.forward.Da(i) = y(21 + i);
    out.sigma_inverse.f0(i) = sigma(9 + i);
    out.sigma_forward.Da(i) = sigma(21 + i);
  }
  out.rms_angle_rad = std::sqrt(angle_sq / static_cast<Scalar>(fixture_up.size));
  return Status::kOk;
}

template Status align_to_fixture(const CalibrationProblem<float>&, const CalibrationResult<float>&,
                                 const QualityReport<float>&, Span<Vec3<float>>, float,
                                 FixtureAlignment<float>&);
template Status align_to_fixture(const CalibrationProblem<double>&,
                                 const CalibrationResult<double>&, const QualityReport<double>&,
                                 Span<Vec3<double>>, double, FixtureAlignment<double>&);

}  // namespace psocal
