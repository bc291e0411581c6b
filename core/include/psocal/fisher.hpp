// The seed's section 3 as a function: how much a set of static poses tells about each parameter.
//
// The Fisher information of the nine canonical parameters per unit variance of the norm
// residual r = g - |f|, I = sum_j J_j^T J_j. Its determinant scores a pose schedule (D-optimal
// design), its condition number says how evenly the parameters are observed, and
// sigma^2 I^-1 is the Cramer-Rao bound for a norm-residual noise sigma (g).
#pragma once

#include "psocal/residuals.hpp"

namespace psocal {

template <typename Scalar>
using Information = Mat<Scalar, 9, 9>;

template <typename Scalar>
struct FisherReport {
  Information<Scalar> information = Information<Scalar>::Zero();  ///< Normalised units, per g^2.
  Scalar determinant = Scalar(0);  ///< det(information); 0 when a parameter is unobserved.
  Scalar condition = Scalar(0);    ///< lambda_max / lambda_min; +inf when singular.
};

/// sum_j J_j^T J_j of the norm residual of poses n_j under m (no eigen-summary).
template <typename Scalar>
Information<Scalar> information_matrix(Span<Vec3<Scalar>> normalised_poses,
                                       const NormalisedModel<Scalar>& m, Scalar gravity);
/// information_matrix() in parts: adds the terms of `normalised_poses` to `information`, in
/// their order (the same sums as one call over every pose, made a part a step).
template <typename Scalar>
void add_information(Information<Scalar>& information, Span<Vec3<Scalar>> normalised_poses,
                     const NormalisedModel<Scalar>& m, Scalar gravity);

/// Poses a stepped information sum (add_information(), add_schedule_information()) takes a
/// step: about 1,700 instructions a pose on the Cortex-M4F, so a step stays well inside a
/// poll's budget.
constexpr std::size_t kInformationPosesPerStep = 4;

/// Information of poses n_j (normalised counts) under the model m.
template <typename Scalar>
FisherReport<Scalar> fisher_information(Span<Vec3<Scalar>> normalised_poses,
                                        const NormalisedModel<Scalar>& m, Scalar gravity);

/// Score of a schedule: the information of ideal poses whose specific force points along
/// `up` (unit vectors in the sensor frame) for a nominal sensor (K = I, f0 = 0).
template <typename Scalar>
FisherReport<Scalar> score_schedule(Span<Vec3<Scalar>> up, Scalar gravity);

/// The information matrix score_schedule() summarises (no eigen-summary).
template <typename Scalar>
Information<Scalar> schedule_information(Span<Vec3<Scalar>> up, Scalar gravity);
/// schedule_information() in parts, as add_information() is information_matrix()'s.
template <typename Scalar>
void add_schedule_information(Information<Scalar>& information, Span<Vec3<Scalar>> up,
                              Scalar gravity);

/// Eigen-decomposition summary of a symmetric information matrix: determinant and condition.
template <typename Scalar>
void summarise(FisherReport<Scalar>& report);
/// The same summary from the information's eigenvalues, ascending (a JacobiEigenvalues run in
/// steps, for a poll loop).
template <typename Scalar>
void summarise(FisherReport<Scalar>& report, const Vec<Scalar, 9>& lambda);

}  // namespace psocal
