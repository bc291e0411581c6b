// What a recording's static intervals support: the linear calibration against models with
// per-axis second-order terms (IEEE 1293's K2), cross-coupling (n_i n_j) and a bias drifting
// in time, chosen by held-out intervals and an information criterion; and each interval's
// standard error as white noise would have it against the block-averaged one, which holds
// for correlated noise too. Host only.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/sim/acquisition.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace psocal::sim {

/// One static interval's mean, in nominal g ((N - zero_g) / scale), with its standard errors.
struct IntervalMean {
  Vec3<double> mean = Vec3<double>::Zero();
  double mid_s = 0.0;  ///< Mid-point in time.
  std::size_t samples = 0;
  Vec3<double> white_se = Vec3<double>::Zero();  ///< Sample deviation / sqrt(samples).
  /// The deviation of block means / sqrt(blocks) for the longest block of 1, 2, 4, ... samples
  /// that leaves 16 blocks: what the mean's error is when neighbouring samples correlate
  /// (larger than white for drifting noise, smaller for a counter's carried fractions).
  Vec3<double> block_se = Vec3<double>::Zero();
  std::size_t block_length = 1;  ///< That block length, samples.
  std::size_t held = 0;          ///< The held pose the pose set made of it (repeats share one).
};

/// The samples of each detected interval (time stamps within [start_s, end_s]) less `trim`
/// at each end; intervals left with fewer than 32 samples are skipped.
std::vector<IntervalMean> interval_means(const Recording& recording,
                                         const AcquisitionReport& report,
                                         const NominalSensor<double>& nominal, SampleKind kind,
                                         std::size_t trim);

/// Terms beyond the linear model f = K n - f0 (K upper triangular). With them
///   f = K q(n, t) - f0,
///   q_i = n_i + k2_i n_i^2 + sum_{j != i} c_ij n_i n_j + d_i (t - t_mid) / 100 s,
/// in the sensor's own axes, so K's triangular form still fixes the rotation.
enum ModelTerms : unsigned {
  kLinear = 0,
  kSecondOrder = 1,    ///< k2_i: 3 parameters.
  kCrossCoupling = 2,  ///< c_ij: 6 parameters.
  kTimeDrift = 4,      ///< d_i: 3 parameters.
};
std::string terms_name(unsigned terms);  ///< "linear", "K2", "K2+cross", ...
int terms_parameters(unsigned terms);    ///< 9 plus the terms'.

struct ModelFit {
  unsigned terms = kLinear;
  int parameters = 9;
  std::vector<double> theta;        ///< K11 K12 K13 K22 K23 K33 f0 (g), then k2, c, d.
  std::vector<double> residuals_g;  ///< g - |f| of each interval.
  double rms_ug = 0.0;              ///< Of the norm residual g - |f| over the intervals.
  double held_out_rms_ug = 0.0;     ///< Each interval predicted by the fit without it.
  double chi2_white = 0.0;          ///< Sum of (residual / white sigma)^2.
  double chi2_block = 0.0;          ///< The same with the block-averaged sigma.
  double chi2_total = 0.0;          ///< With block-averaged and between-interval noise.
  double bic_total = 0.0;           ///< chi2_total + parameters ln(intervals).
  double lm_cost = 0.0;             ///< Sum of squared residuals (g^2) from the linear start,
  double swarm_cost = 0.0;          ///< and from the swarm's best (then polished): the same
                                    ///< minimum when the two agree. Linear model: equal.
  /// 1-sigma of f0 (micro-g) and K's diagonal (ppm): from white sigma, block sigma, and from
  /// the total (block plus between-interval) sigma, scaled up by sqrt(chi2_total / dof) when
  /// that exceeds one: the honest one.
  Vec3<double> f0_sigma_white_ug = Vec3<double>::Zero();
  Vec3<double> f0_sigma_block_ug = Vec3<double>::Zero();
  Vec3<double> f0_sigma_honest_ug = Vec3<double>::Zero();
  Vec3<double> k_sigma_honest_ppm = Vec3<double>::Zero();
};

struct RecordingAnalysis {
  std::vector<IntervalMean> intervals;
  double white_expected_ug = 0.0;  ///< RMS over intervals of the white-noise norm sigma.
  double block_expected_ug = 0.0;  ///< The same with the block-averaged errors.
  /// Repeats of one pose: the RMS deviation of the linear model's residuals from their pose's
  /// mean (pooled, n/(n-1) per pose). No model term tells repeats of a pose apart (a drift
  /// in time aside), so this is noise between intervals that block averaging within one
  /// interval cannot see.
  double repeat_scatter_ug = 0.0;
  /// The noise between intervals: sqrt(max(0, scatter^2 - the repeats' mean block variance)).
  double between_ug = 0.0;
  double total_expected_ug = 0.0;      ///< RMS over intervals of the total norm sigma.
  std::size_t repeated_intervals = 0;  ///< Intervals in poses taken more than once.
  std::size_t repeated_poses = 0;
  /// Each interval's norm sigma (micro-g): white, block-averaged, and total (block plus
  /// between intervals), projected with the linear fit's K.
  std::vector<double> white_sigma_ug, block_sigma_ug, total_sigma_ug;
  std::vector<ModelFit> models;  ///< linear, K2, cross, K2+cross, drift, K2+drift.
  std::size_t chosen_bic = 0;    ///< Index into models: the lowest BIC (total sigma).
  /// The fewest parameters among the models within 5 % of the lowest held-out RMS.
  std::size_t chosen_held_out = 0;
};

/// Analyses the intervals of `report` (at least 19, so every model is over-determined; fewer
/// is std::invalid_argument). The swarm (core's SwarmOptimizer) searches each extended model
/// in a box around the linear fit, seeded there; Gauss-Newton-Levenberg-Marquardt polishes.
RecordingAnalysis analyse_recording(const Recording& recording, const AcquisitionReport& report,
                                    const AcquisitionSettings& settings, std::uint32_t seed = 1);

}  // namespace psocal::sim
