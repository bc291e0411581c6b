#include "psocal/newton.hpp"

#include <Eigen/LU>

namespace psocal {

template <typename Scalar>
Status newton_solve(const CalibrationProblem<Scalar>& problem, const NewtonConfig<Scalar>& config,
                    NewtonResult<Scalar>& result) {
  constexpr int kN = 12;
  constexpr Parameterization kP = Parameterization::kFull12;
  result = NewtonResult<Scalar>{};
  if (problem.pose_count() < std::size_t{kN}) return result.status = Status::kTooFewPoses;
  if (problem.pose_count() > std::size_t{kN} || config.max_iterations == 0) {
    return result.status = Status::kInvalidArgument;
  }
  Vec<Scalar, kN> theta;
  pack(kP, NormalisedModel<Scalar>{}, theta.data());  // nominal start
  result.jacobian_rank = kN;
  Mat<Scalar, kN, kN> J;
  Vec<Scalar, kN> F;
  for (;;) {
    const NormalisedModel<Scalar> m = unpack(kP, theta.data());
    for (int j = 0; j < kN; ++j) {
      // F_j = |f|^2 - g^2 = -e_j, so its Jacobian row is minus the e-row.
      Scalar row[kMaxDimension];
      F(j) = -residual_row(ResidualKind::kModulusSquared, kP, m, problem.normalised_pose(j),
                           problem.gravity(), row);
      for (int k = 0; k < kN; ++k) J(j, k) = -row[k];
    }
    ++result.evaluations;
    result.model = m;
    result.cost = F.squaredNorm();
    if (!all_finite(F) || !all_finite(J)) return result.status = Status::kDiverged;
    if (F.cwiseAbs().maxCoeff() <= config.tolerance) return result.status = Status::kOk;
    if (result.iterations >= config.max_iterations) return result.status = Status::kNotConverged;
    const Eigen::FullPivLU<Mat<Scalar, kN, kN>> lu(J);
    const int rank = static_cast<int>(lu.rank());
    if (rank < result.jacobian_rank) result.jacobian_rank = rank;
    if (rank == 0) return result.status = Status::kSingularJacobian;
    theta -= lu.solve(F);
    ++result.iterations;
  }
}

template Status newton_solve(const CalibrationProblem<float>&, const NewtonConfig<float>&,
                             NewtonResult<float>&);
template Status newton_solve(const CalibrationProblem<double>&, const NewtonConfig<double>&,
                             NewtonResult<double>&);

}  // namespace psocal
