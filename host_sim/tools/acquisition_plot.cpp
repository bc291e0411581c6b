// calibrate --plot: what the detector saw and what it kept.
#include "plots.hpp"

#include "psocal/sim/plot.hpp"

#include <cstdio>
#include <sstream>

namespace psocal::sim::tool {

std::string plot_acquisition(const std::string& directory, const Recording& recording,
                             const AcquisitionReport& report, const AcquisitionSettings& settings) {
  const NominalSensor<double>& n = settings.nominal;
  const bool rate = settings.sample_kind == SampleKind::kAccumulated;
  // A few thousand points per panel show the motion; more only make the file bigger.
  const std::size_t step = recording.samples.size() / 12000 + 1;
  std::ostringstream data;
  data.precision(7);
  for (std::size_t i = 0; i < recording.samples.size(); i += step) {
    const CountSample& s = recording.samples[i];
    const double seconds = s.interval_us * 1e-6;
    Vec3<double> g;
    for (int axis = 0; axis < 3; ++axis) {
      const double value = rate ? s.counts[axis] / seconds : s.counts[axis];
      g(axis) = (value - n.zero_g(axis)) / n.scale(axis);
    }
    data << recording.time_s[i] << ' ' << g(0) << ' ' << g(1) << ' ' << g(2) << ' ' << g.norm()
         << '\n';
  }

  std::ostringstream script;
  char line[256];
  for (const DetectedInterval& i : report.intervals) {
    // Intervals that became (or replaced) a pose in a stronger shade than merged repeats.
    std::snprintf(line, sizeof line,
                  "set object rect from %.4f, graph 0 to %.4f, graph 1 behind fc rgb '%s' "
                  "fs solid 0.45 noborder\n",
                  i.start_s, i.end_s,
                  i.outcome == PoseAdded::kKeptExisting ? "#c8e6c9" : "#81c784");
    script << line;
  }
  std::snprintf(line, sizeof line,
                "set multiplot layout 2,1 title '%zu static intervals (shaded; dark: used as a "
                "pose, light: merged into one), %zu distinct poses'\n",
                report.intervals.size(), report.poses.size());
  script << line
         << "set grid\nset key outside right\nset ylabel 'nominal g'\nset format x ''\n"
            "set lmargin 10\nset rmargin 12\n"
            "plot 'acquisition.dat' u 1:2 w l lw 1 lc rgb '#d62728' t 'x', "
            "'' u 1:3 w l lw 1 lc rgb '#2ca02c' t 'y', '' u 1:4 w l lw 1 lc rgb '#1f77b4' t 'z'\n"
            "set format x '%g'\nset xlabel 'time (s)'\nset ylabel '|N| (nominal g)'\n"
            "set yrange [0.8:1.2]\n"
            "plot 'acquisition.dat' u 1:5 w l lw 1 lc rgb 'black' t '|N|'\n"
            "unset multiplot\n";
  Figure figure;
  figure.name = "acquisition";
  figure.data = data.str();
  figure.script = script.str();
  figure.width = 1000;
  figure.height = 600;
  return render(directory, figure);
}

}  // namespace psocal::sim::tool
