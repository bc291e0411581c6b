// The certificate of a calibration: a lower bound on eq. (7) over every calibration whose bias
// obeys |f0| <= f_max, and the region where any calibration that fits better must lie.
//
// From L = d^2 S(P, q) (closed_form.hpp) with d = g^2 - |f0|^2 >= g^2 - f_max^2 > 0 and
// S >= S_min: L >= (g^2 - f_max^2)^2 S_min for every such calibration. Any (K, f0) with
// L <= L(result) therefore has S(x) <= L(result) / (g^2 - f_max^2)^2, an ellipsoid around the
// least-squares x, which bounds |f0| again, tighter; a few rounds of this shrink the region.
// docs/calibration.md derives each step and says what is first order.
#pragma once

#include "psocal/closed_form.hpp"
#include "psocal/fisher.hpp"

namespace psocal {

template <typename Scalar>
struct Certificate {
  Scalar bias_bound = Scalar(0);   ///< f_max, g: every claim holds over |f0| <= this.
  Scalar lower_bound = Scalar(0);  ///< No calibration within bias_bound has a smaller eq. (7), g^4.
  Scalar relative_gap = Scalar(1);          ///< (cost - lower_bound) / cost; 0 for an exact fit.
  Scalar tightened_bias_bound = Scalar(0);  ///< |f0| of every better calibration is below this, g.
  /// Half-width of the region holding every better calibration, in units of each canonical
  /// parameter's 1-sigma, the largest over the nine (first order in the region's size).
  Scalar region_sigma = Scalar(0);
  bool certified = false;  ///< region_sigma <= the configured threshold and |f0| <= bias_bound.
};

/// The certificate computed in three bounded parts (the bound, the 1-sigma, the region), one
/// per step(), so a poll loop stays responsive; certify() runs the same parts at once, with
/// bit-identical results.
template <typename Scalar>
class CertificateWork {
 public:
  /// Checks the arguments as certify() does and prepares the parts; the poses and the fit
  /// must outlive the work. kOk when step() has parts to run.
  Status start(Span<Vec3<Scalar>> poses, Scalar gravity, Scalar f_max,
               const AlgebraicFit<Scalar>& fit, const AlgebraicVector<Scalar>& x,
               const NormalisedModel<Scalar>& model, Scalar threshold);
  /// Runs the next part; false once the certificate is complete (or start() failed).
  bool step();
  /// The certificate so far (complete once step() returned false).
  const Certificate<Scalar>& certificate() const { return out_; }
  /// The nine canonical 1-sigma (after the second part).
  const Vec<Scalar, 9>& sigma() const { return sigma_; }

 private:
  void bound();
  void uncertainty();
  void region();

  Span<Vec3<Scalar>> poses_{};
  Scalar gravity_ = Scalar(0);
  Scalar threshold_ = Scalar(0);
  Scalar f_max_ = Scalar(0);
  const AlgebraicFit<Scalar>* fit_ = nullptr;
  AlgebraicVector<Scalar> x_ = AlgebraicVector<Scalar>::Zero();
  NormalisedModel<Scalar> model_{};
  Scalar rho_ = Scalar(0);
  Scalar norm_squares_ = Scalar(0);
  Vec<Scalar, 9> sigma_ = Vec<Scalar, 9>::Zero();
  Certificate<Scalar> out_{};
  std::uint8_t part_ = 3;  // 0 bound, 1 uncertainty, 2 region, 3 done
};

/// Certificate of `model` on `poses` (normalised), given the algebraic fit of the same poses
/// and its solution x. f_max must be below gravity; `threshold` (sigma) > 0. kInvalidArgument
/// otherwise; kNonFiniteInput on NaN. `sigma` is written with the nine canonical 1-sigma
/// (norm residual, variance sum r^2 / (poses - 9)) when given.
template <typename Scalar>
Status certify(Span<Vec3<Scalar>> poses, Scalar gravity, Scalar f_max,
               const AlgebraicFit<Scalar>& fit, const AlgebraicVector<Scalar>& x,
               const NormalisedModel<Scalar>& model, Scalar threshold, Certificate<Scalar>& out,
               Vec<Scalar, 9>* sigma = nullptr);

}  // namespace psocal
