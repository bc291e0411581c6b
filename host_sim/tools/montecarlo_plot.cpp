// montecarlo --plot: are the errors as small as the Cramer-Rao bound says they can be?
#include "plots.hpp"

#include "psocal/sim/plot.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace psocal::sim::tool {

std::string plot_montecarlo(const std::string& directory,
                            const std::vector<StandardisedErrors>& methods) {
  constexpr double kLimit = 6.0;
  constexpr double kWidth = 0.25;
  constexpr int kBins = static_cast<int>(2 * kLimit / kWidth);
  std::ostringstream data;
  std::ostringstream plot;
  plot << "plot ";
  const char* colours[] = {"#2ca02c", "#1f77b4", "#ff7f0e", "#9467bd"};
  for (std::size_t m = 0; m < methods.size(); ++m) {
    std::vector<double> counts(kBins, 0.0);
    double outside = 0.0;
    double finite = 0.0;
    double sum_squares = 0.0;
    for (double z : methods[m].errors) {
      if (!std::isfinite(z)) continue;
      finite += 1.0;
      sum_squares += z * z;
      const int bin = static_cast<int>(std::floor((z + kLimit) / kWidth));
      if (bin < 0 || bin >= kBins) {
        outside += 1.0;
      } else {
        counts[static_cast<std::size_t>(bin)] += 1.0;
      }
    }
    // Density, so that the histogram compares directly with the normal density.
    for (int b = 0; b < kBins; ++b) {
      const double centre = -kLimit + (b + 0.5) * kWidth;
      const double density =
          finite > 0.0 ? counts[static_cast<std::size_t>(b)] / (finite * kWidth) : 0.0;
      data << centre << ' ' << density << '\n';
    }
    data << "\n\n";
    char title[200];
    std::snprintf(title, sizeof title, "%s (RMS %.2f, %.2f %% beyond +-%g)",
                  methods[m].method.c_str(), finite > 0.0 ? std::sqrt(sum_squares / finite) : 0.0,
                  finite > 0.0 ? 100.0 * outside / finite : 0.0, kLimit);
    // Underscores would be subscripts in gnuplot's enhanced text; wider lines first so that
    // identical histograms (pso and pso_lm usually are) stay visible under each other.
    std::string name = title;
    for (std::size_t at = name.find('_'); at != std::string::npos; at = name.find('_', at + 2)) {
      name.insert(at, "\\");
    }
    plot << "'montecarlo_errors.dat' index " << m << " u 1:2 w histeps lw " << 4 - m % 3
         << " lc rgb '" << colours[m % 4] << "' t '" << name << "', ";
  }
  plot << "exp(-x*x/2)/sqrt(2*pi) w l lw 1 dt 2 lc rgb 'black' t 'standard normal'\n";

  std::ostringstream script;
  script << "set grid\nset xrange [-" << kLimit << ":" << kLimit << "]\nset samples 400\n"
         << "set xlabel '(estimate - truth) / sqrt(CRB), nine canonical parameters pooled'\n"
            "set ylabel 'density'\n"
            "set title 'Monte Carlo errors against the Cramer-Rao bound'\n"
            "set key top left font ',9'\n"
         << plot.str();
  Figure figure;
  figure.name = "montecarlo_errors";
  figure.data = data.str();
  figure.script = script.str();
  return render(directory, figure);
}

}  // namespace psocal::sim::tool
