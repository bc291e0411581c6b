// The few dense decompositions the core needs, written for small fixed sizes.
//
// Eigen's general decompositions reach for aligned_malloc for their workspace on targets
// without alloca (newlib), which a heap-free image cannot link. These are short, bounded and
// allocate nothing anywhere.
#pragma once

#include "psocal/types.hpp"

#include <cmath>

namespace psocal {

/// In-place Cholesky factor A = L L^T of a symmetric positive-definite matrix: the lower
/// triangle of `a` becomes L (the upper is ignored). False when `a` is not positive definite.
template <typename Scalar, int N>
bool cholesky(Mat<Scalar, N, N>& a) {
  for (int j = 0; j < N; ++j) {
    Scalar d = a(j, j);
    for (int k = 0; k < j; ++k) d -= a(j, k) * a(j, k);
    if (!(d > Scalar(0))) return false;
    a(j, j) = std::sqrt(d);
    for (int i = j + 1; i < N; ++i) {
      Scalar v = a(i, j);
      for (int k = 0; k < j; ++k) v -= a(i, k) * a(j, k);
      a(i, j) = v / a(j, j);
    }
  }
  return true;
}

/// Solves L L^T x = b for a factor from cholesky().
template <typename Scalar, int N>
Vec<Scalar, N> cholesky_solve(const Mat<Scalar, N, N>& l, const Vec<Scalar, N>& b) {
  Vec<Scalar, N> y;
  for (int i = 0; i < N; ++i) {
    Scalar v = b(i);
    for (int k = 0; k < i; ++k) v -= l(i, k) * y(k);
    y(i) = v / l(i, i);
  }
  Vec<Scalar, N> x;
  for (int i = N - 1; i >= 0; --i) {
    Scalar v = y(i);
    for (int k = i + 1; k < N; ++k) v -= l(k, i) * x(k);
    x(i) = v / l(i, i);
  }
  return x;
}

/// (L L^T)^-1 for a factor from cholesky().
template <typename Scalar, int N>
Mat<Scalar, N, N> cholesky_inverse(const Mat<Scalar, N, N>& l) {
  Mat<Scalar, N, N> inverse;
  for (int j = 0; j < N; ++j) {
    inverse.col(j) = cholesky_solve<Scalar, N>(l, Vec<Scalar, N>::Unit(j));
  }
  return inverse;
}

/// log det(L L^T) for a factor from cholesky().
template <typename Scalar, int N>
Scalar cholesky_log_det(const Mat<Scalar, N, N>& l) {
  Scalar sum = Scalar(0);
  for (int i = 0; i < N; ++i) sum += std::log(l(i, i));
  return Scalar(2) * sum;
}

/// The eigenvalues of a symmetric matrix by cyclic Jacobi rotations, a few rotations per
/// step(), so a poll loop can run it in bounded slices: start(a), step() until it returns
/// false, then eigenvalues(). At most kMaxSweeps sweeps of N (N - 1) / 2 rotations (each sweep
/// at least squares the off-diagonal mass once it is small), each sweep begun by the
/// convergence test; a step makes at most kRotationsPerStep rotations, so at most kMaxSteps
/// calls of step() in all.
template <typename Scalar, int N>
class JacobiEigenvalues {
 public:
  static constexpr int kMaxSweeps = 30;
  static constexpr int kRotationsPerStep = N;
  static constexpr int kRotationsPerSweep = N * (N - 1) / 2;
  static constexpr int kMaxSteps =
      kMaxSweeps * ((kRotationsPerSweep + kRotationsPerStep - 1) / kRotationsPerStep) + 1;

  /// Starts on the symmetric matrix `a` (copied).
  void start(const Mat<Scalar, N, N>& a) {
    a_ = a;
    start();
  }
  /// The matrix the next start() runs on, for a caller that builds it in place (in steps);
  /// rotated towards its eigenvalues once started.
  Mat<Scalar, N, N>& matrix() { return a_; }
  /// Starts on the symmetric matrix already in matrix().
  void start() {
    sweeps_ = 0;
    p_ = 0;
    q_ = 1;
    done_ = false;
  }
  /// Up to kRotationsPerStep rotations of the sweep under way (a sweep begins with the test
  /// that may end the run); true while work remains.
  bool step() {
    if (done_) return false;
    if (p_ == 0 && q_ == 1 && !converging()) {
      done_ = true;
      return false;
    }
    for (int r = 0; r < kRotationsPerStep && p_ < N - 1; ++r) {
      rotate(p_, q_);
      if (++q_ == N) {
        ++p_;
        q_ = p_ + 1;
      }
    }
    if (p_ == N - 1) {  // the sweep is complete
      ++sweeps_;
      p_ = 0;
      q_ = 1;
    }
    return true;
  }
  /// True once step() has returned false.
  bool done() const { return done_; }
  /// The eigenvalues, ascending (meaningful once done()).
  Vec<Scalar, N> eigenvalues() const {
    Vec<Scalar, N> lambda = a_.diagonal();
    for (int i = 1; i < N; ++i) {  // insertion sort: N is small
      const Scalar v = lambda(i);
      int j = i - 1;
      for (; j >= 0 && lambda(j) > v; --j) lambda(j + 1) = lambda(j);
      lambda(j + 1) = v;
    }
    return lambda;
  }

 private:
  // The rotation in the (p, q) plane that zeroes a(p, q).
  void rotate(int p, int q) {
    const Scalar apq = a_(p, q);
    if (apq == Scalar(0)) return;
    const Scalar theta = (a_(q, q) - a_(p, p)) / (Scalar(2) * apq);
    const Scalar t = (theta >= Scalar(0) ? Scalar(1) : Scalar(-1)) /
                     (std::abs(theta) + std::sqrt(theta * theta + Scalar(1)));
    const Scalar c = Scalar(1) / std::sqrt(t * t + Scalar(1));
    const Scalar s = t * c;
    for (int k = 0; k < N; ++k) {
      const Scalar akp = a_(k, p);
      const Scalar akq = a_(k, q);
      a_(k, p) = c * akp - s * akq;
      a_(k, q) = s * akp + c * akq;
    }
    for (int k = 0; k < N; ++k) {
      const Scalar apk = a_(p, k);
      const Scalar aqk = a_(q, k);
      a_(p, k) = c * apk - s * aqk;
      a_(q, k) = s * apk + c * aqk;
    }
  }

  // Another sweep is due: sweeps remain and the off-diagonal mass is not yet negligible.
  bool converging() const {
    if (sweeps_ == kMaxSweeps) return false;
    const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
    Scalar off = Scalar(0);
    Scalar total = Scalar(0);
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) {
        total += a_(i, j) * a_(i, j);
        if (i != j) off += a_(i, j) * a_(i, j);
      }
    }
    return off > eps * eps * total;
  }

  Mat<Scalar, N, N> a_ = Mat<Scalar, N, N>::Zero();
  int sweeps_ = 0;
  int p_ = 0;  // the next rotation of the sweep under way, in the (p, q) plane
  int q_ = 1;
  bool done_ = true;
};

/// Eigenvalues of a symmetric matrix, ascending: JacobiEigenvalues run to its end in one call.
template <typename Scalar, int N>
Vec<Scalar, N> symmetric_eigenvalues(const Mat<Scalar, N, N>& a) {
  JacobiEigenvalues<Scalar, N> jacobi;
  jacobi.start(a);
  while (jacobi.step()) {
  }
  return jacobi.eigenvalues();
}

/// QR decomposition of a 3x3 matrix by Givens rotations: k = q u, q orthogonal (det +1),
/// u upper triangular.
template <typename Scalar>
void qr3(const Mat3<Scalar>& k, Mat3<Scalar>& q, Mat3<Scalar>& u) {
  u = k;
  q.setIdentity();
  const int rows[3][2] = {{0, 1}, {0, 2}, {1, 2}};  // zero u(1,0), u(2,0), u(2,1)
  const int cols[3] = {0, 0, 1};
  for (int r = 0; r < 3; ++r) {
    const int i = rows[r][0];
    const int j = rows[r][1];
    const Scalar a = u(i, cols[r]);
    const Scalar b = u(j, cols[r]);
    const Scalar h = std::sqrt(a * a + b * b);
    if (h == Scalar(0)) continue;
    const Scalar c = a / h;
    const Scalar s = b / h;
    for (int col = 0; col < 3; ++col) {
      const Scalar ui = u(i, col);
      const Scalar uj = u(j, col);
      u(i, col) = c * ui + s * uj;
      u(j, col) = -s * ui + c * uj;
      // q accumulates the transposed rotations so that k = q u holds throughout.
      const Scalar qi = q(col, i);
      const Scalar qj = q(col, j);
      q(col, i) = c * qi + s * qj;
      q(col, j) = -s * qi + c * qj;
    }
    u(j, cols[r]) = Scalar(0);
  }
}

}  // namespace psocal
