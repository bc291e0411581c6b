// Model terms and noise of a recording's static intervals (recording_analysis.hpp).
#include "psocal/sim/recording_analysis.hpp"

#include "psocal/swarm_optimizer.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace psocal::sim {
namespace {

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

constexpr double kDriftTime = 100.0;  // seconds: d_i is the drift per 100 s
constexpr unsigned kAllTerms[] = {kLinear,        kSecondOrder,
                                  kCrossCoupling, kSecondOrder | kCrossCoupling,
                                  kTimeDrift,     kSecondOrder | kTimeDrift};

struct Sampled {
  double mean = 0.0, white = 0.0, block = 0.0;
  std::size_t block_length = 1;
};

Sampled statistics(const std::vector<double>& x) {
  Sampled s;
  const std::size_t n = x.size();
  double sum = 0.0;
  for (double v : x) sum += v;
  s.mean = sum / static_cast<double>(n);
  auto deviation_of_means = [&](std::size_t b) {
    const std::size_t blocks = n / b;
    double m2 = 0.0, mean = 0.0;
    std::vector<double> means(blocks);
    for (std::size_t k = 0; k < blocks; ++k) {
      double block_sum = 0.0;
      for (std::size_t i = 0; i < b; ++i) block_sum += x[k * b + i];
      means[k] = block_sum / static_cast<double>(b);
      mean += means[k];
    }
    mean /= static_cast<double>(blocks);
    for (double m : means) m2 += (m - mean) * (m - mean);
    return std::sqrt(m2 / static_cast<double>(blocks - 1) / static_cast<double>(blocks));
  };
  s.white = deviation_of_means(1);
  s.block = s.white;
  for (std::size_t b = 2; n / b >= 16; b *= 2) {
    s.block = deviation_of_means(b);
    s.block_length = b;
  }
  return s;
}

// The calibrated specific force of interval j under theta.
Vec3<double> force(const VecX& theta, unsigned terms, const IntervalMean& m, double t_mid) {
  Vec3<double> q = m.mean;
  int at = 9;
  if (terms & kSecondOrder) {
    for (int i = 0; i < 3; ++i) q(i) += theta(at + i) * m.mean(i) * m.mean(i);
    at += 3;
  }
  if (terms & kCrossCoupling) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        if (j == i) continue;
        q(i) += theta(at++) * m.mean(i) * m.mean(j);
      }
    }
  }
  if (terms & kTimeDrift) {
    for (int i = 0; i < 3; ++i) q(i) += theta(at + i) * (m.mid_s - t_mid) / kDriftTime;
  }
  Mat3<double> k;
  k << theta(0), theta(1), theta(2), 0.0, theta(3), theta(4), 0.0, 0.0, theta(5);
  return k * q - Vec3<double>(theta(6), theta(7), theta(8));
}

struct Problem {
  const std::vector<IntervalMean>* intervals = nullptr;
  std::vector<bool> use;  // intervals in the fit
  unsigned terms = kLinear;
  double gravity = 1.0;
  double t_mid = 0.0;

  double residual(const VecX& theta, std::size_t j) const {
    return gravity - force(theta, terms, (*intervals)[j], t_mid).norm();
  }
  double cost(const VecX& theta) const {
    double c = 0.0;
    for (std::size_t j = 0; j < use.size(); ++j) {
      if (use[j]) c += residual(theta, j) * residual(theta, j);
    }
    return c;
  }
  MatX jacobian(const VecX& theta) const {
    MatX jac(static_cast<Eigen::Index>(use.size()), theta.size());
    for (Eigen::Index p = 0; p < theta.size(); ++p) {
      const double h = 1e-7 * std::max(1.0, std::abs(theta(p)));
      VecX plus = theta, minus = theta;
      plus(p) += h;
      minus(p) -= h;
      for (std::size_t j = 0; j < use.size(); ++j) {
        jac(static_cast<Eigen::Index>(j), p) =
            use[j] ? (residual(plus, j) - residual(minus, j)) / (2 * h) : 0.0;
      }
    }
    return jac;
  }
  VecX residuals(const VecX& theta) const {
    VecX r(static_cast<Eigen::Index>(use.size()));
    for (std::size_t j = 0; j < use.size(); ++j) {
      r(static_cast<Eigen::Index>(j)) = use[j] ? residual(theta, j) : 0.0;
    }
    return r;
  }
};

// Levenberg-Marquardt on the unweighted norm residuals.
VecX polish(const Problem& problem, VecX theta) {
  double lambda = 1e-3;
  double cost = problem.cost(theta);
  for (int iteration = 0; iteration < 200; ++iteration) {
    const MatX jac = problem.jacobian(theta);
    const VecX r = problem.residuals(theta);
    const MatX jtj = jac.transpose() * jac;
    const VecX jtr = jac.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 20 && !improved; ++tries) {
      MatX damped = jtj;
      damped.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-12);
      const VecX step = damped.ldlt().solve(-jtr);
      const VecX candidate = theta + step;
      const double c = problem.cost(candidate);
      if (std::isfinite(c) && c < cost) {
        const bool converged = cost - c < 1e-15 * std::max(cost, 1e-30) + 1e-30;
        theta = candidate;
        cost = c;
        lambda = std::max(lambda / 10.0, 1e-12);
        improved = true;
        if (converged) return theta;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return theta;
}

class SwarmObjective final : public Objective<double> {
 public:
  explicit SwarmObjective(const Problem& problem) : problem_(problem) {}
  int dimension() const override { return terms_parameters(problem_.terms); }
  double evaluate(const double* x) const override {
    const VecX theta = Eigen::Map<const VecX>(x, dimension());
    return problem_.cost(theta);
  }

 private:
  const Problem& problem_;
};

constexpr int kMaxParameters = 21;
using AnalysisSwarm = SwarmOptimizer<double, kMaxParameters, 40>;

// The swarm over a box around `linear` (extra terms from zero), seeded there, then polished.
VecX swarm_search(const Problem& problem, const VecX& start, std::uint32_t seed) {
  const int dim = terms_parameters(problem.terms);
  std::vector<double> lower(static_cast<std::size_t>(dim)), upper(lower.size());
  for (int p = 0; p < dim; ++p) {
    const double half = p < 9 ? (p == 0 || p == 3 || p == 5 ? 0.02 : 0.01) : 0.01;
    lower[static_cast<std::size_t>(p)] = start(p) - half;
    upper[static_cast<std::size_t>(p)] = start(p) + half;
  }
  SwarmConfig<double> config;
  config.max_iterations = 400;
  config.schedule_iterations = 400;
  config.stagnation_iterations = 60;
  auto swarm = std::make_unique<AnalysisSwarm>();
  const SwarmObjective objective(problem);
  if (swarm->start(objective, lower.data(), upper.data(), config, seed, start.data()) !=
      Status::kOk) {
    throw std::runtime_error("recording analysis: the swarm refused its box");
  }
  swarm->run();
  return polish(problem, Eigen::Map<const VecX>(swarm->best_position(), dim));
}

// Standard errors (as variances per interval, in g^2) projected onto the norm residual.
std::vector<double> norm_variances(const std::vector<IntervalMean>& intervals, const VecX& linear,
                                   bool block) {
  Mat3<double> k;
  k << linear(0), linear(1), linear(2), 0.0, linear(3), linear(4), 0.0, 0.0, linear(5);
  std::vector<double> out;
  for (const IntervalMean& m : intervals) {
    const Vec3<double> f = force(linear, kLinear, m, 0.0);
    const Vec3<double> g = k.transpose() * (f / f.norm());
    const Vec3<double> se = block ? m.block_se : m.white_se;
    out.push_back(g.cwiseProduct(se).squaredNorm());
  }
  return out;
}

double chi2(const VecX& r, const std::vector<double>& variance) {
  double c = 0.0;
  for (Eigen::Index j = 0; j < r.size(); ++j)
    c += r(j) * r(j) / variance[static_cast<std::size_t>(j)];
  return c;
}

// Sandwich covariance of the unweighted fit for residual variances `variance`.
MatX covariance(const MatX& jac, const std::vector<double>& variance) {
  const MatX inverse = (jac.transpose() * jac).inverse();
  MatX meat = MatX::Zero(jac.cols(), jac.cols());
  for (Eigen::Index j = 0; j < jac.rows(); ++j) {
    meat += variance[static_cast<std::size_t>(j)] * jac.row(j).transpose() * jac.row(j);
  }
  return inverse * meat * inverse;
}

}  // namespace

std::string terms_name(unsigned terms) {
  if (terms == kLinear) return "linear";
  std::string name;
  auto add = [&](const char* part) { name += name.empty() ? part : std::string("+") + part; };
  if (terms & kSecondOrder) add("K2");
  if (terms & kCrossCoupling) add("cross");
  if (terms & kTimeDrift) add("drift");
  return name;
}

int terms_parameters(unsigned terms) {
  return 9 + ((terms & kSecondOrder) ? 3 : 0) + ((terms & kCrossCoupling) ? 6 : 0) +
         ((terms & kTimeDrift) ? 3 : 0);
}

std::vector<IntervalMean> interval_means(const Recording& recording,
                                         const AcquisitionReport& report,
                                         const NominalSensor<double>& nominal, SampleKind kind,
                                         std::size_t trim) {
  std::vector<IntervalMean> out;
  for (const DetectedInterval& interval : report.intervals) {
    const auto first =
        std::lower_bound(recording.time_s.begin(), recording.time_s.end(), interval.start_s - 1e-9);
    const auto last =
        std::upper_bound(recording.time_s.begin(), recording.time_s.end(), interval.end_s + 1e-9);
    // Without the detector window's length at each end: samples there can belong to the
    // start or end of a motion that the window's dispersion had not yet seen.
    const auto begin = static_cast<std::size_t>(first - recording.time_s.begin()) + trim;
    const auto end = static_cast<std::size_t>(last - recording.time_s.begin()) - trim;
    if (end < begin + 32 || end > recording.samples.size()) continue;  // too short for blocks
    IntervalMean m;
    m.samples = end - begin;
    m.mid_s = 0.5 * (interval.start_s + interval.end_s);
    m.held = interval.held;
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> x;
      x.reserve(m.samples);
      for (std::size_t i = begin; i < end; ++i) {
        const CountSample& s = recording.samples[i];
        const double value =
            kind == SampleKind::kLevel ? s.counts[axis] : s.counts[axis] / (1e-6 * s.interval_us);
        x.push_back((value - nominal.zero_g(axis)) / nominal.scale(axis));
      }
      const Sampled st = statistics(x);
      m.mean(axis) = st.mean;
      m.white_se(axis) = st.white;
      m.block_se(axis) = st.block;
      if (axis == 0) m.block_length = st.block_length;
    }
    out.push_back(m);
  }
  return out;
}

RecordingAnalysis analyse_recording(const Recording& recording, const AcquisitionReport& report,
                                    const AcquisitionSettings& settings, std::uint32_t seed) {
  RecordingAnalysis a;
  a.intervals = interval_means(recording, report, settings.nominal, settings.sample_kind,
                               settings.detector.window);
  const std::size_t n = a.intervals.size();
  if (n < 19) {
    throw std::invalid_argument("recording analysis: " + std::to_string(n) +
                                " intervals of 32 samples or more, 19 needed");
  }
  Problem problem;
  problem.intervals = &a.intervals;
  problem.use.assign(n, true);
  problem.gravity = settings.nominal.gravity;
  problem.t_mid = 0.5 * (a.intervals.front().mid_s + a.intervals.back().mid_s);

  VecX linear = VecX::Zero(9);
  linear(0) = linear(3) = linear(5) = 1.0;
  problem.terms = kLinear;
  linear = polish(problem, linear);
  const std::vector<double> white = norm_variances(a.intervals, linear, false);
  const std::vector<double> block = norm_variances(a.intervals, linear, true);
  double w = 0.0, b = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    w += white[j];
    b += block[j];
  }
  a.white_expected_ug = 1e6 * std::sqrt(w / static_cast<double>(n));
  a.block_expected_ug = 1e6 * std::sqrt(b / static_cast<double>(n));

  problem.terms = kLinear;
  std::vector<double> total;
  // Scatter of the repeats of each pose about their own mean, under the linear model.
  {
    const VecX r = problem.residuals(linear);
    std::size_t poses = 0;
    for (const IntervalMean& m : a.intervals) poses = std::max(poses, m.held + 1);
    double squares = 0.0, dof = 0.0, repeat_block = 0.0;
    for (std::size_t pose = 0; pose < poses; ++pose) {
      double sum = 0.0, sum2 = 0.0, count = 0.0;
      for (std::size_t j = 0; j < n; ++j) {
        if (a.intervals[j].held != pose) continue;
        sum += r(static_cast<Eigen::Index>(j));
        sum2 += r(static_cast<Eigen::Index>(j)) * r(static_cast<Eigen::Index>(j));
        repeat_block += block[j];
        count += 1.0;
      }
      if (count < 2.0) continue;
      squares += sum2 - sum * sum / count;
      dof += count - 1.0;
      a.repeated_intervals += static_cast<std::size_t>(count);
      ++a.repeated_poses;
    }
    const double scatter2 = dof > 0.0 ? squares / dof : 0.0;
    const double between2 =
        a.repeated_intervals > 0
            ? std::max(0.0, scatter2 - repeat_block / static_cast<double>(a.repeated_intervals))
            : 0.0;
    a.repeat_scatter_ug = 1e6 * std::sqrt(scatter2);
    a.between_ug = 1e6 * std::sqrt(between2);
    for (std::size_t j = 0; j < n; ++j) {
      total.push_back(block[j] + between2);
      a.white_sigma_ug.push_back(1e6 * std::sqrt(white[j]));
      a.block_sigma_ug.push_back(1e6 * std::sqrt(block[j]));
      a.total_sigma_ug.push_back(1e6 * std::sqrt(total[j]));
    }
    double t = 0.0;
    for (double v : total) t += v;
    a.total_expected_ug = 1e6 * std::sqrt(t / static_cast<double>(n));
  }
  for (unsigned terms : kAllTerms) {
    ModelFit fit;
    fit.terms = terms;
    fit.parameters = terms_parameters(terms);
    problem.terms = terms;
    problem.use.assign(n, true);
    VecX start = VecX::Zero(fit.parameters);
    start.head(9) = linear;
    VecX theta = polish(problem, start);
    fit.lm_cost = problem.cost(theta);
    fit.swarm_cost = fit.lm_cost;
    if (terms != kLinear) {
      const VecX swarmed = swarm_search(problem, start, seed);
      fit.swarm_cost = problem.cost(swarmed);
      if (fit.swarm_cost < fit.lm_cost) theta = swarmed;
    }
    fit.theta.assign(theta.data(), theta.data() + theta.size());
    const VecX r = problem.residuals(theta);
    fit.residuals_g.assign(r.data(), r.data() + r.size());
    fit.rms_ug = 1e6 * std::sqrt(r.squaredNorm() / static_cast<double>(n));
    fit.chi2_white = chi2(r, white);
    fit.chi2_block = chi2(r, block);
    fit.chi2_total = chi2(r, total);
    fit.bic_total = fit.chi2_total + fit.parameters * std::log(static_cast<double>(n));

    double held_out = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      problem.use.assign(n, true);
      problem.use[j] = false;
      const VecX without = polish(problem, theta);
      held_out += problem.residual(without, j) * problem.residual(without, j);
    }
    problem.use.assign(n, true);
    fit.held_out_rms_ug = 1e6 * std::sqrt(held_out / static_cast<double>(n));

    const MatX jac = problem.jacobian(theta);
    const MatX c_white = covariance(jac, white);
    const MatX c_block = covariance(jac, block);
    const MatX c_total = covariance(jac, total);
    const double dof = static_cast<double>(n) - fit.parameters;
    const double inflation = std::max(1.0, fit.chi2_total / dof);
    for (int i = 0; i < 3; ++i) {
      fit.f0_sigma_white_ug(i) = 1e6 * std::sqrt(c_white(6 + i, 6 + i));
      fit.f0_sigma_block_ug(i) = 1e6 * std::sqrt(c_block(6 + i, 6 + i));
      fit.f0_sigma_honest_ug(i) = 1e6 * std::sqrt(c_total(6 + i, 6 + i) * inflation);
      const int diagonal = i == 0 ? 0 : (i == 1 ? 3 : 5);
      fit.k_sigma_honest_ppm(i) =
          1e6 * std::sqrt(c_total(diagonal, diagonal) * inflation) / theta(diagonal);
    }
    a.models.push_back(fit);
  }
  double best_held_out = a.models.front().held_out_rms_ug;
  for (std::size_t m = 1; m < a.models.size(); ++m) {
    if (a.models[m].bic_total < a.models[a.chosen_bic].bic_total) a.chosen_bic = m;
    best_held_out = std::min(best_held_out, a.models[m].held_out_rms_ug);
  }
  // Held-out: the fewest parameters within 5 % of the best (ties go to the simpler model).
  for (std::size_t m = 0; m < a.models.size(); ++m) {
    const ModelFit& f = a.models[m];
    const ModelFit& chosen = a.models[a.chosen_held_out];
    if (f.held_out_rms_ug <= 1.05 * best_held_out &&
        (chosen.held_out_rms_ug > 1.05 * best_held_out || f.parameters < chosen.parameters)) {
      a.chosen_held_out = m;
    }
  }
  return a;
}

}  // namespace psocal::sim
