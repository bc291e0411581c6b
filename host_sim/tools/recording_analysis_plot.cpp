// calibrate --analyse --plot: is each interval's residual within what its noise explains?
#include "plots.hpp"

#include "psocal/sim/plot.hpp"

#include <sstream>

namespace psocal::sim::tool {

std::string plot_recording_analysis(const std::string& directory,
                                    const RecordingAnalysis& analysis) {
  const ModelFit& linear = analysis.models.front();
  const ModelFit& second_order = analysis.models[1];
  std::ostringstream data;
  for (std::size_t j = 0; j < analysis.intervals.size(); ++j) {
    data << j << ' ' << analysis.intervals[j].mid_s << ' ' << 1e6 * linear.residuals_g[j] << ' '
         << 1e6 * second_order.residuals_g[j] << ' ' << analysis.white_sigma_ug[j] << ' '
         << analysis.block_sigma_ug[j] << ' ' << analysis.total_sigma_ug[j] << '\n';
  }
  std::ostringstream script;
  script << "set grid\nset xlabel 'interval (time order)'\nset ylabel 'norm residual g - |f| "
            "(micro-g)'\nset title 'Recording: residual per interval against its noise'\n"
            "set key top left font ',9'\n"
            "plot 'recording_residuals.dat' u 1:(2*$7):(-2*$7) w filledcurves "
            "fc rgb '#eeeeee' t '+-2 sigma, block-averaged and between intervals', "
            "'' u 1:(2*$6):(-2*$6) w filledcurves "
            "fc rgb '#cccccc' t '+-2 sigma, block-averaged', "
            "'' u 1:(2*$5) w l lc rgb 'black' dt 2 t '+-2 sigma, white', "
            "'' u 1:(-2*$5) w l lc rgb 'black' dt 2 notitle, "
            "'' u 1:3 w lp pt 7 ps 0.7 lc rgb '#d62728' t 'linear model', "
            "'' u 1:4 w lp pt 5 ps 0.6 lc rgb '#1f77b4' t 'with K2'\n";
  Figure figure;
  figure.name = "recording_residuals";
  figure.data = data.str();
  figure.script = script.str();
  return render(directory, figure);
}

}  // namespace psocal::sim::tool
