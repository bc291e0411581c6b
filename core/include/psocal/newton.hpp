// The seed's baseline: Newton iteration on the twelve pose equations of eq. (6),
//   F_j(theta) = |K N_j - f0|^2 - g^2 = 0,   j = 1..12,
// over the paper's twelve parameters, from the nominal start (K = nominal, f0 = 0).
//
// Implemented as the paper describes it, so that its behaviour can be reported honestly: the
// 12x12 Jacobian has rank 9 everywhere (the rotation gauge), so each step solves a singular
// system. A full-pivot LU reveals the rank and returns one of the many solutions (the free
// gauge directions set to zero); with noise the 12 equations are inconsistent and the
// iteration cannot satisfy them all.
#pragma once

#include "psocal/calibration_problem.hpp"

namespace psocal {

template <typename Scalar>
struct NewtonConfig {
  std::uint32_t max_iterations = 50;                                    ///< Iteration budget, >= 1.
  Scalar tolerance = Eigen::NumTraits<Scalar>::epsilon() * Scalar(64);  ///< On max_j |F_j|, g^2.
};

template <typename Scalar>
struct NewtonResult {
  Status status = Status::kNotConverged;  ///< kOk when max_j |F_j| <= tolerance.
  NormalisedModel<Scalar> model{};        ///< Last iterate (not canonical).
  Scalar cost = Scalar(0);                ///< Eq. (7) at the last iterate.
  std::uint32_t iterations = 0;           ///< Newton steps taken.
  std::uint32_t evaluations = 0;  ///< Evaluations of the twelve equations and their Jacobian.
  int jacobian_rank = 0;          ///< Smallest numerical rank of J met on the way.
};

/// Runs the baseline. kTooFewPoses below 12 poses, kInvalidArgument above 12 (the method
/// needs a square system) or for a zero budget; kSingularJacobian when J vanishes; kDiverged
/// when the iterate leaves the finite numbers; kNotConverged when the budget runs out.
template <typename Scalar>
Status newton_solve(const CalibrationProblem<Scalar>& problem, const NewtonConfig<Scalar>& config,
                    NewtonResult<Scalar>& result);

}  // namespace psocal
