#include "report.hpp"

#include "psocal/firmware/record_model.hpp"

namespace psocal::sim::tool::firmware_run {

bool passed(const ResultSet& r) {
  const auto& quality = r.items[static_cast<std::size_t>(protocol::ResultItem::kQuality)];
  return r.complete() && quality && quality->verdict == 0;
}

Json to_json(const Calibration& c) {
  Json out = Json::object();
  Json ka = Json::array(), da = Json::array(), ka_sigma = Json::array(), da_sigma = Json::array();
  ForwardModel<double> truth;
  if (canonicalise(c.truth, truth) != Status::kOk) throw std::runtime_error("singular truth");
  Json truth_ka = Json::array(), truth_da = Json::array();
  double ka_error = 0, da_error = 0;
  for (std::uint8_t i = 0; i < static_cast<std::uint8_t>(protocol::ResultItem::kQuality); ++i) {
    const auto& item = c.results.items[i];
    const double value = item ? item->value : NAN;
    const double sigma = item ? item->sigma : NAN;
    if (i < 6) {
      const double t = truth.Ka(firmware::ka_row(i), firmware::ka_column(i));
      ka.push_back(number(value));
      ka_sigma.push_back(number(sigma));
      truth_ka.push_back(t);
      ka_error = std::max(ka_error, std::abs(value - t));
    } else {
      const double t = truth.Da(i - 6);
      da.push_back(number(value));
      da_sigma.push_back(number(sigma));
      truth_da.push_back(t);
      da_error = std::max(da_error, std::abs(value - t));
    }
  }
  const auto& quality = c.results.items[static_cast<std::size_t>(protocol::ResultItem::kQuality)];
  out["Ka"] = ka;  // canonical upper triangle 11 12 13 22 23 33, counts/s per g
  out["Da"] = da;  // counts/s
  out["sigma_Ka"] = ka_sigma;
  out["sigma_Da"] = da_sigma;
  out["residual_rms_ug"] = quality ? number(quality->value) : Json(nullptr);
  out["poses"] = quality ? Json(quality->poses) : Json(nullptr);
  out["verdict"] = quality ? Json(quality->verdict) : Json(nullptr);
  out["passed"] = passed(c.results);
  const auto& certificate =
      c.results.items[static_cast<std::size_t>(protocol::ResultItem::kCertificate)];
  if (certificate && (certificate->certificate_flags & protocol::kCertificateKnown)) {
    out["certified"] = (certificate->certificate_flags & protocol::kCertified) != 0;
    out["region_sigma"] = number(certificate->region_sigma);
    out["relative_gap"] = number(certificate->relative_gap);
    out["rejected_poses"] = certificate->rejected_poses;
    out["ambiguous"] = (certificate->certificate_flags & protocol::kAmbiguous) != 0;
  }
  out["record_counter"] = c.record_counter;
  out["truth_Ka"] = truth_ka;
  out["truth_Da"] = truth_da;
  out["max_abs_error_Ka"] = number(ka_error);
  out["max_abs_error_Da"] = number(da_error);
  return out;
}

std::string summary(const char* what, const ResultSet& r) {
  const auto& quality = r.items[static_cast<std::size_t>(protocol::ResultItem::kQuality)];
  std::string s = std::string(what) + ": Ka11 " +
                  text("%.2f", r.value(protocol::ResultItem::kKa11)) + ", Ka22 " +
                  text("%.2f", r.value(protocol::ResultItem::kKa22)) + ", Ka33 " +
                  text("%.2f", r.value(protocol::ResultItem::kKa33)) + " counts/s per g; Da " +
                  text("%.2f", r.value(protocol::ResultItem::kDax)) + " " +
                  text("%.2f", r.value(protocol::ResultItem::kDay)) + " " +
                  text("%.2f", r.value(protocol::ResultItem::kDaz)) + " counts/s";
  if (quality) {
    s += text("; residual %.2f micro-g, verdict ", quality->value) +
         (quality->verdict == 0 ? "pass" : "FAIL");
  }
  return s;
}

bool same_parameters(const ResultSet& a, const ResultSet& b) {
  if (!a.complete() || !b.complete()) return false;
  for (std::size_t i = 0; i < protocol::kResultItems; ++i) {
    if (a.items[i]->value != b.items[i]->value || a.items[i]->sigma != b.items[i]->sigma ||
        a.items[i]->verdict != b.items[i]->verdict) {
      return false;
    }
  }
  return true;
}

}  // namespace psocal::sim::tool::firmware_run
