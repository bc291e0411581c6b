// Fixed-size linear-algebra types shared by the core. Nothing here allocates.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstddef>

namespace psocal {

template <typename Scalar>
using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
template <typename Scalar>
using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
template <typename Scalar, int Rows, int Cols>
using Mat = Eigen::Matrix<Scalar, Rows, Cols>;
template <typename Scalar, int Rows>
using Vec = Eigen::Matrix<Scalar, Rows, 1>;

/// A read-only view of `size` contiguous elements; the viewed storage must outlive the view.
template <typename T>
struct Span {
  const T* data = nullptr;  ///< First element, or null when empty.
  std::size_t size = 0;     ///< Number of elements.
  const T& operator[](std::size_t i) const { return data[i]; }
  const T* begin() const { return data; }
  const T* end() const { return data + size; }
};

/// True when every coefficient of `m` is a finite number.
template <typename Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    if (!std::isfinite(m.coeff(i))) return false;
  }
  return true;
}

}  // namespace psocal
