// Figures through gnuplot: a data file and a script are written next to the PNG, so a figure
// can be restyled or re-rendered by hand (`gnuplot NAME.gp` in its directory).
#pragma once

#include <string>

namespace psocal::sim {

/// True when a `gnuplot` executable runs.
bool gnuplot_available();

/// "pngcairo" when gnuplot offers it (antialiased), otherwise "png".
std::string png_terminal();

struct Figure {
  std::string name;    ///< Base name: NAME.dat, NAME.gp and NAME.png.
  std::string data;    ///< Contents of NAME.dat (blocks separated by two blank lines).
  std::string script;  ///< gnuplot commands after the terminal and output are set; the data
                       ///< file is '<NAME>.dat' in the current directory.
  int width = 900;     ///< Pixels.
  int height = 540;
};

/// Writes the figure's files into `directory` (created if missing), runs gnuplot there and
/// returns the PNG's path. Throws std::runtime_error when gnuplot fails or writes no image.
std::string render(const std::string& directory, const Figure& figure);

}  // namespace psocal::sim
