#include "psocal/sim/plot.hpp"

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

namespace psocal::sim {
namespace {

// Single-quoted for the shell; the paths come from the command line, so refuse what could
// break out of the quotes instead of escaping it.
std::string quoted(const std::string& path) {
  if (path.find('\'') != std::string::npos) {
    throw std::runtime_error("plot: path contains a single quote: " + path);
  }
  return "'" + path + "'";
}

}  // namespace

bool gnuplot_available() { return std::system("gnuplot --version > /dev/null 2>&1") == 0; }

std::string png_terminal() {
  static const std::string terminal = [] {
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen("gnuplot -e 'set terminal' 2>&1", "r"),
                                               pclose);
    std::string listing;
    if (pipe) {
      std::array<char, 4096> buffer{};
      for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe.get())) > 0;) {
        listing.append(buffer.data(), n);
      }
    }
    return std::string(listing.find("pngcairo") != std::string::npos ? "pngcairo" : "png");
  }();
  return terminal;
}

std::string render(const std::string& directory, const Figure& figure) {
  namespace fs = std::filesystem;
  fs::create_directories(directory);
  const fs::path dir(directory);
  const std::string png = figure.name + ".png";
  {
    std::ofstream data(dir / (figure.name + ".dat"));
    data << figure.data;
    std::ofstream script(dir / (figure.name + ".gp"));
    const std::string terminal = png_terminal();
    script << "set terminal " << terminal << " size " << figure.width << "," << figure.height
           << (terminal == "pngcairo" ? " font 'sans,10'" : "") << "\n"
           << "set output '" << png << "'\n"
           << figure.script << "\n";
    if (!data || !script) throw std::runtime_error("plot: cannot write into " + directory);
  }
  fs::remove(dir / png);
  const std::string command =
      "cd " + quoted(directory) + " && gnuplot " + quoted(figure.name + ".gp") + " 1>&2";
  if (std::system(command.c_str()) != 0) {
    throw std::runtime_error("plot: gnuplot failed on " + (dir / (figure.name + ".gp")).string());
  }
  std::error_code ec;
  if (!fs::exists(dir / png) || fs::file_size(dir / png, ec) == 0) {
    throw std::runtime_error("plot: gnuplot wrote no image " + (dir / png).string());
  }
  return (dir / png).string();
}

}  // namespace psocal::sim
