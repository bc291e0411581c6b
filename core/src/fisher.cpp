#include "psocal/fisher.hpp"

#include "psocal/small_linalg.hpp"

#include <limits>

namespace psocal {

template <typename Scalar>
void summarise(FisherReport<Scalar>& report) {
  summarise(report, symmetric_eigenvalues<Scalar, 9>(report.information));
}

template <typename Scalar>
void summarise(FisherReport<Scalar>& report, const Vec<Scalar, 9>& lambda) {
  report.determinant = lambda.prod();
  const Scalar smallest = lambda(0);
  report.condition =
      smallest > Scalar(0) ? lambda(8) / smallest : std::numeric_limits<Scalar>::infinity();
  if (!(report.determinant > Scalar(0))) report.determinant = Scalar(0);
}

template <typename Scalar>
void add_information(Information<Scalar>& information, Span<Vec3<Scalar>> poses,
                     const NormalisedModel<Scalar>& m, Scalar gravity) {
  Vec<Scalar, 9> row;
  for (const Vec3<Scalar>& n : poses) {
    residual_row(ResidualKind::kNorm, Parameterization::kGaugeFixed9, m, n, gravity, row.data());
    information.noalias() += row * row.transpose();
  }
}

template <typename Scalar>
Information<Scalar> information_matrix(Span<Vec3<Scalar>> poses, const NormalisedModel<Scalar>& m,
                                       Scalar gravity) {
  Information<Scalar> information = Information<Scalar>::Zero();
  add_information(information, poses, m, gravity);
  return information;
}

template <typename Scalar>
FisherReport<Scalar> fisher_information(Span<Vec3<Scalar>> poses, const NormalisedModel<Scalar>& m,
                                        Scalar gravity) {
  FisherReport<Scalar> report;
  report.information = information_matrix(poses, m, gravity);
  summarise(report);
  return report;
}

template <typename Scalar>
void add_schedule_information(Information<Scalar>& information, Span<Vec3<Scalar>> up,
                              Scalar gravity) {
  const NormalisedModel<Scalar> nominal;
  Vec<Scalar, 9> row;
  for (const Vec3<Scalar>& u : up) {
    const Vec3<Scalar> n = gravity * u.normalized();
    residual_row(ResidualKind::kNorm, Parameterization::kGaugeFixed9, nominal, n, gravity,
                 row.data());
    information.noalias() += row * row.transpose();
  }
}

template <typename Scalar>
Information<Scalar> schedule_information(Span<Vec3<Scalar>> up, Scalar gravity) {
  Information<Scalar> information = Information<Scalar>::Zero();
  add_schedule_information(information, up, gravity);
  return information;
}

template <typename Scalar>
FisherReport<Scalar> score_schedule(Span<Vec3<Scalar>> up, Scalar gravity) {
  FisherReport<Scalar> report;
  report.information = schedule_information(up, gravity);
  summarise(report);
  return report;
}

template void summarise(FisherReport<float>&);
template void summarise(FisherReport<double>&);
template void summarise(FisherReport<float>&, const Vec<float, 9>&);
template void summarise(FisherReport<double>&, const Vec<double, 9>&);
template void add_schedule_information(Information<float>&, Span<Vec3<float>>, float);
template void add_schedule_information(Information<double>&, Span<Vec3<double>>, double);
template void add_information(Information<float>&, Span<Vec3<float>>, const NormalisedModel<float>&,
                              float);
template void add_information(Information<double>&, Span<Vec3<double>>,
                              const NormalisedModel<double>&, double);
template Information<float> schedule_information(Span<Vec3<float>>, float);
template Information<double> schedule_information(Span<Vec3<double>>, double);
template Information<float> information_matrix(Span<Vec3<float>>, const NormalisedModel<float>&,
                                               float);
template Information<double> information_matrix(Span<Vec3<double>>, const NormalisedModel<double>&,
                                                double);
template FisherReport<float> fisher_information(Span<Vec3<float>>, const NormalisedModel<float>&,
                                                float);
template FisherReport<double> fisher_information(Span<Vec3<double>>, const NormalisedModel<double>&,
                                                 double);
template FisherReport<float> score_schedule(Span<Vec3<float>>, float);
template FisherReport<double> score_schedule(Span<Vec3<double>>, double);

}  // namespace psocal
