#include "psocal/levenberg_marquardt.hpp"

#include "psocal/small_linalg.hpp"

namespace psocal {

template <typename Scalar>
Scalar LevenbergMarquardt<Scalar>::linearise() {
  const NormalisedModel<Scalar> m = unpack(p_, theta_.data());
  normal_.setZero();
  gradient_.setZero();
  Vector row = Vector::Zero();
  Scalar sum = Scalar(0);
  for (std::size_t j = 0; j < problem_->pose_count(); ++j) {
    const Scalar r = residual_row(config_.residual, p_, m, problem_->normalised_pose(j),
                                  problem_->gravity(), row.data());
    sum += r * r;
    // Entries past dim stay zero, so the fixed-size products are exact for every layout.
    normal_.noalias() += row * row.transpose();
    gradient_ += r * row;
  }
  ++evaluations_;
  return sum;
}

template <typename Scalar>
Scalar LevenbergMarquardt<Scalar>::cost_at(const Vector& theta) const {
  const NormalisedModel<Scalar> m = unpack(p_, theta.data());
  Scalar sum = Scalar(0);
  for (std::size_t j = 0; j < problem_->pose_count(); ++j) {
    const Scalar r =
        residual(config_.residual, m, problem_->normalised_pose(j), problem_->gravity());
    sum += r * r;
  }
  return sum;
}

template <typename Scalar>
Status LevenbergMarquardt<Scalar>::start(const CalibrationProblem<Scalar>& problem,
                                         Parameterization p, const Scalar* theta,
                                         const PolishConfig<Scalar>& config) {
  running_ = false;
  if (config.max_iterations == 0 || problem.pose_count() == 0 ||
      !(config.step_tolerance > Scalar(0)) || !(config.initial_damping > Scalar(0))) {
    return status_ = Status::kInvalidArgument;
  }
  problem_ = &problem;
  p_ = p;
  config_ = config;
  theta_.setZero();
  for (int k = 0; k < dimension(p); ++k) theta_(k) = theta[k];
  iterations_ = 0;
  evaluations_ = 0;
  relinearise_ = false;
  lambda_ = config.initial_damping;
  if (!all_finite(theta_)) return status_ = Status::kNonFiniteInput;
  cost_ = linearise();
  if (!std::isfinite(cost_)) return status_ = Status::kNonFiniteInput;
  running_ = true;
  status_ = Status::kNotConverged;
  return Status::kOk;
}

template <typename Scalar>
bool LevenbergMarquardt<Scalar>::step() {
  if (!running_) return false;
  if (relinearise_) {  // the second half of an accepted iteration
    relinearise_ = false;
    cost_ = linearise();
    lambda_ = lambda_ / Scalar(3) > Scalar(1e-12) ? lambda_ / Scalar(3) : Scalar(1e-12);
    if (tiny_) {
      running_ = false;
      status_ = Status::kOk;
    }
    return end_iteration();
  }
  const int dim = dimension(p_);
  if (cost_ == Scalar(0)) {  // an exact fit: nothing left to improve
    running_ = false;
    status_ = Status::kOk;
    return false;
  }
  // Marquardt's scaling: damp each parameter by its own curvature, so the step is invariant
  // to the units of the parameters.
  Matrix damped = normal_;
  for (int k = 0; k < dim; ++k) {
    const Scalar d = normal_(k, k) > Scalar(0) ? normal_(k, k) : Scalar(1);
    damped(k, k) += lambda_ * d;
  }
  // Unused coordinates (k >= dim) have a zero gradient and a unit diagonal: their step is 0,
  // so one fixed-size solve serves every layout.
  for (int k = dim; k < kMaxDimension; ++k) damped(k, k) = Scalar(1);
  Vector delta = Vector::Constant(Scalar(NAN));  // a failed factorisation rejects the step
  if (cholesky<Scalar, kMaxDimension>(damped)) {
    delta = -cholesky_solve<Scalar, kMaxDimension>(damped, gradient_);
  }
  ++iterations_;
  const Vector candidate = theta_ + delta;
  const Scalar candidate_cost = all_finite(delta) ? cost_at(candidate) : Scalar(NAN);
  ++evaluations_;
  const Scalar scale = theta_.cwiseAbs().maxCoeff();
  const bool tiny = delta.cwiseAbs().maxCoeff() <= config_.step_tolerance * scale;
  if (candidate_cost <= cost_) {
    theta_ = candidate;
    tiny_ = tiny;
    relinearise_ = true;  // the next step linearises at the new point
    return true;
  } else {
    // No descent even from a step the size of rounding: theta is the minimum to precision.
    if (tiny) {
      running_ = false;
      status_ = Status::kOk;
    }
    lambda_ *= Scalar(4);
    if (!std::isfinite(lambda_)) {
      running_ = false;
      status_ = Status::kDiverged;
    }
  }
  return end_iteration();
}

template <typename Scalar>
bool LevenbergMarquardt<Scalar>::end_iteration() {
  if (running_ && iterations_ >= config_.max_iterations) {
    running_ = false;
    status_ = Status::kNotConverged;
  }
  return running_;
}

template <typename Scalar>
Status LevenbergMarquardt<Scalar>::run() {
  while (step()) {
  }
  return status_;
}

template class LevenbergMarquardt<float>;
template class LevenbergMarquardt<double>;

}  // namespace psocal
