// Levenberg-Marquardt polish of a calibration: from the swarm's best point to the exact
// minimum of the chosen residuals, one bounded iteration per step() (an accepted iteration in
// two: the damped solve and the candidate's cost, then the linearisation at the new point).
#pragma once

#include "psocal/calibration_problem.hpp"

namespace psocal {

template <typename Scalar>
struct PolishConfig {
  ResidualKind residual = ResidualKind::kModulusSquared;  ///< kModulusSquared minimises eq. (7).
  std::uint32_t max_iterations = 60;                      ///< Accepted plus rejected steps, >= 1.
  /// Converged when a step changes no parameter by more than this times the largest |theta|.
  Scalar step_tolerance = Eigen::NumTraits<Scalar>::epsilon() * Scalar(4);
  Scalar initial_damping = Scalar(1e-4);  ///< lambda of the first step, relative to diag(J^T J).
};

template <typename Scalar>
class LevenbergMarquardt {
 public:
  /// Starts from theta (dimension(p) entries), which is copied; kOk when started.
  /// kInvalidArgument for a zero budget or an empty problem; kNonFiniteInput when theta or its
  /// cost is not finite.
  Status start(const CalibrationProblem<Scalar>& problem, Parameterization p, const Scalar* theta,
               const PolishConfig<Scalar>& config);
  /// One damped Gauss-Newton iteration, or half of an accepted one: the step that accepts a
  /// candidate leaves its linearisation to the next (the same work in the same order as one
  /// call, so run() and any stepping give the same result). Returns false once finished
  /// (see status()).
  bool step();
  /// Steps until finished; returns status().
  Status run();

  /// kNotConverged while running or when the budget ran out; kOk once converged; kDiverged.
  Status status() const { return status_; }
  /// Current (best) parameters.
  const Scalar* position() const { return theta_.data(); }
  /// Sum of squared residuals of the chosen kind at position().
  Scalar cost() const { return cost_; }
  /// Iterations taken.
  std::uint32_t iterations() const { return iterations_; }
  /// Residual-vector evaluations (each with its Jacobian when accepted).
  std::uint32_t evaluations() const { return evaluations_; }
  /// True while step() has work left.
  bool running() const { return running_; }

 private:
  using Vector = Vec<Scalar, kMaxDimension>;
  using Matrix = Mat<Scalar, kMaxDimension, kMaxDimension>;
  Scalar linearise();  // fills normal_ and gradient_ at theta_, returns the cost
  Scalar cost_at(const Vector& theta) const;
  bool end_iteration();  // the budget's check that ends every iteration; running_

  const CalibrationProblem<Scalar>* problem_ = nullptr;
  Parameterization p_ = Parameterization::kGaugeFixed9;
  PolishConfig<Scalar> config_{};
  Vector theta_ = Vector::Zero();
  Vector gradient_ = Vector::Zero();
  Matrix normal_ = Matrix::Zero();
  Scalar cost_ = Scalar(0);
  Scalar lambda_ = Scalar(0);
  std::uint32_t iterations_ = 0;
  std::uint32_t evaluations_ = 0;
  bool running_ = false;
  bool relinearise_ = false;  // an accepted candidate waits for its linearisation
  bool tiny_ = false;         // that candidate's step was below the tolerance
  Status status_ = Status::kNotConverged;
};

}  // namespace psocal
