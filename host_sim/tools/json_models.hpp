// JSON forms of the models psocal-sim reports.
#pragma once

#include "psocal/certificate.hpp"
#include "psocal/model.hpp"

#include <nlohmann/json.hpp>

#include <cmath>

namespace psocal::sim::tool {

using Json = nlohmann::ordered_json;

/// A number, or null when it is not finite (JSON has no infinity).
inline Json number(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

inline Json to_json(const Mat3<double>& m) {
  Json rows = Json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({number(m(i, 0)), number(m(i, 1)), number(m(i, 2))});
  return rows;
}

inline Json to_json(const Vec3<double>& v) { return {number(v(0)), number(v(1)), number(v(2))}; }

/// {"Ka", "Da", "K", "f0"} of one canonical calibration.
inline Json to_json(const ForwardModel<double>& forward, const InverseModel<double>& inverse) {
  Json out = Json::object();
  out["Ka"] = to_json(forward.Ka);
  out["Da"] = to_json(forward.Da);
  out["K"] = to_json(inverse.K);
  out["f0"] = to_json(inverse.f0);
  return out;
}

/// {"certified", "lower_bound_g4", "relative_gap", "region_sigma", "bias_bound_g",
/// "tightened_bias_bound_g"} of one certificate.
inline Json to_json(const Certificate<double>& c) {
  Json out = Json::object();
  out["certified"] = c.certified;
  out["lower_bound_g4"] = number(c.lower_bound);
  out["relative_gap"] = number(c.relative_gap);
  out["region_sigma"] = number(c.region_sigma);
  out["bias_bound_g"] = number(c.bias_bound);
  out["tightened_bias_bound_g"] = number(c.tightened_bias_bound);
  return out;
}

}  // namespace psocal::sim::tool
