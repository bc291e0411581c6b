// psocal-sim stream and calibrate as a user runs them: the JSON report, the exit status and
// the error messages; the real recording; and the gnuplot figures.
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

namespace {

using Json = nlohmann::json;
namespace fs = std::filesystem;

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string slurp(const fs::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(PSOCAL_TEST_OUTPUT) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Runs psocal-sim with `arguments`, stderr captured into `dir`.
Outcome run(const std::string& arguments, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string command =
      std::string(PSOCAL_SIM_EXECUTABLE) + " " + arguments + " 2> '" + err.string() + "'";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run " + command);
  Outcome r;
  std::array<char, 4096> buffer{};
  for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) {
    r.out.append(buffer.data(), n);
  }
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = slurp(err);
  return r;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

void expect_model_keys(const Json& model) {
  for (const char* key : {"Ka", "K"}) {
    ASSERT_EQ(model.at(key).size(), 3u) << key;
    for (const Json& row : model.at(key)) EXPECT_EQ(row.size(), 3u) << key;
  }
  EXPECT_EQ(model.at("Da").size(), 3u);
  EXPECT_EQ(model.at("f0").size(), 3u);
}

TEST(CalibrateTool, StreamThenCalibrateReportsTheDocumentedJson) {
  const fs::path dir = scratch("round_trip");
  const fs::path file = dir / "stream.txt";
  ASSERT_EQ(run("stream --out " + quoted(file) + " --seed 2", dir).exit_code, 0);
  const Outcome r = run("calibrate " + quoted(file) + " --json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j.at("status"), "ok");
  EXPECT_EQ(j.at("verdict"), "pass");
  EXPECT_EQ(j.at("intervals").size(), 12u);
  ASSERT_EQ(j.at("poses").size(), 12u);
  for (const Json& pose : j.at("poses")) {
    EXPECT_EQ(pose.at("mean").size(), 3u);
    EXPECT_EQ(pose.at("standard_error").size(), 3u);
    EXPECT_GT(pose.at("duration_s").get<double>(), 1.0);
  }
  expect_model_keys(j.at("params"));
  expect_model_keys(j.at("sigma"));
  EXPECT_EQ(j["params"]["Ka"][2][0].get<double>(), 0.0);  // canonical gauge
  EXPECT_LT(j.at("residual_rms_ug").get<double>(), 100.0);
  EXPECT_GT(j.at("condition").get<double>(), 1.0);
}

TEST(CalibrateTool, AdcStreamWithDropsAlignsToTheFixture) {
  const fs::path dir = scratch("adc_fixture");
  const fs::path file = dir / "stream.txt";
  ASSERT_EQ(
      run("stream --kind adc --drop 0.002 --dwell-s 8 --pose-error-deg 0.5 --out " + quoted(file),
          dir)
          .exit_code,
      0);
  const Outcome r =
      run("calibrate " + quoted(file) + " --kind adc --fixture-sigma-deg 0.5 --json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j.at("verdict"), "pass");
  EXPECT_GT(j.at("recording").at("gaps").get<int>(), 0);
  ASSERT_TRUE(j.contains("fixture"));
  expect_model_keys(j["fixture"]["params"]);
  EXPECT_LT(j["fixture"]["rms_angle_deg"].get<double>(), 1.0);
  EXPECT_EQ(j["fixture"]["schedule_poses"].size(), 12u);
}

TEST(CalibrateTool, AnUnreadableFileFailsNamingTheStatus) {
  const fs::path dir = scratch("missing");
  const Outcome r = run("calibrate " + quoted(dir / "no-such-file.txt"), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot open"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("invalid_argument"), std::string::npos) << r.err;
}

TEST(CalibrateTool, AMalformedLineFailsNamingTheLine) {
  const fs::path dir = scratch("malformed");
  const fs::path file = dir / "bad.txt";
  std::ofstream(file) << "# time x y z\n0.00 1 2 3\n0.01 1 2 3\n0.02 1 two 3\n";
  const Outcome r = run("calibrate " + quoted(file) + " --json", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("line 4"), std::string::npos) << r.err;
  EXPECT_EQ(Json::parse(r.out).at("status"), "invalid_argument");
}

TEST(CalibrateTool, ALineOfSeparatorsOnlyIsSkippedNotACrash) {
  const fs::path dir = scratch("separators");
  const fs::path file = dir / "separators.txt";
  std::ofstream(file) << "# time x y z\n,,;\n0.00 1 2 3\n ; \n0.01 1 2 3\n";
  const Outcome r = run("calibrate " + quoted(file) + " --json", dir);
  EXPECT_EQ(r.exit_code, 2) << "an error exit, not a signal: " << r.err;
  EXPECT_EQ(Json::parse(r.out).at("status"), "too_few_poses");
}

TEST(CalibrateTool, OneStillPoseIsTooFewPoses) {
  const fs::path dir = scratch("too_few");
  const fs::path file = dir / "still.csv";
  {
    std::ofstream out(file);
    out << "time,x,y,z\n";
    for (int k = 0; k < 500; ++k) out << k * 0.01 << ",32768," << 32768 + (k % 2) << ",36768\n";
  }
  const Outcome r = run("calibrate " + quoted(file) + " --kind adc --json", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("too_few_poses"), std::string::npos) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j.at("status"), "too_few_poses");
  EXPECT_EQ(j.at("poses").size(), 1u);
}

TEST(RealRecording, XsensRecordingPassesWithTheDocumentedCommand) {
  const fs::path data = PSOCAL_XSENS_RECORDING;
  if (!fs::exists(data)) {
    GTEST_SKIP() << "this test reads the real recording " << data.string()
                 << " (../shared/data/xsens_acc.mat from the repository root), which is absent";
  }
  const fs::path dir = scratch("xsens");
  const Outcome r =
      run("calibrate " + quoted(data) + " --kind adc --scale 4000 --zero-g 32768 --json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j.at("verdict"), "pass");
  const std::size_t intervals = j.at("intervals").size();
  EXPECT_GE(intervals, 30u);
  EXPECT_LE(intervals, 45u);
  EXPECT_GE(j.at("poses").size(), 12u);
  EXPECT_LE(j.at("poses").size(), 20u);
  EXPECT_LT(j.at("residual_rms_ug").get<double>(), 200.0);
}

// Issue 15 item 6: what the recording supports. The issue measured 102.6 ug (linear), 99.7
// (K2) and 95.2 (drift) over the untrimmed intervals; the analysis trims the detector window.
TEST(RealRecording, AnalyseFindsNoiseBetweenIntervalsRatherThanSecondOrderTerms) {
  const fs::path data = PSOCAL_XSENS_RECORDING;
  if (!fs::exists(data)) GTEST_SKIP() << "the real recording " << data.string() << " is absent";
  const Outcome r =
      run("calibrate " + quoted(data) + " --kind adc --scale 4000 --zero-g 32768 --analyse --json",
          scratch("xsens_analyse"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j.at("intervals").get<int>(), 38);
  const Json& models = j.at("models");
  ASSERT_EQ(models.size(), 6u);
  EXPECT_EQ(models[0].at("model"), "linear");
  EXPECT_NEAR(models[0].at("rms_ug").get<double>(), 102.6, 3.0);
  EXPECT_EQ(models[1].at("model"), "K2");
  EXPECT_NEAR(models[1].at("rms_ug").get<double>(), 99.7, 3.0);
  EXPECT_EQ(models[4].at("model"), "drift");
  EXPECT_NEAR(models[4].at("rms_ug").get<double>(), 95.2, 3.0);
  // K2 fits the intervals it saw better and predicts the ones it did not see worse.
  EXPECT_GT(models[1].at("held_out_rms_ug").get<double>(),
            models[0].at("held_out_rms_ug").get<double>());
  EXPECT_EQ(j.at("chosen_bic"), "linear");
  EXPECT_EQ(j.at("chosen_held_out"), "linear");
  EXPECT_GT(j.at("between_ug").get<double>(), 2.0 * j.at("white_expected_ug").get<double>());
  const double dof = 38 - 9;
  EXPECT_GT(models[0].at("chi2_white").get<double>() / dof, 10.0);
  EXPECT_LT(models[0].at("chi2_total").get<double>() / dof, 1.5);
}

bool have_gnuplot() { return std::system("gnuplot --version > /dev/null 2>&1") == 0; }

void expect_png(const fs::path& png) {
  ASSERT_TRUE(fs::exists(png)) << png;
  EXPECT_GT(fs::file_size(png), 1000u);
  EXPECT_EQ(slurp(png).substr(1, 3), "PNG");
}

TEST(Plot, CalibrateRendersTheStreamWithItsIntervals) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path dir = scratch("plot_calibrate");
  const fs::path file = dir / "stream.txt";
  ASSERT_EQ(run("stream --dwell-s 3 --out " + quoted(file), dir).exit_code, 0);
  const Outcome r = run("calibrate " + quoted(file) + " --plot " + quoted(dir / "figures"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "figures" / "acquisition.png");
  EXPECT_TRUE(fs::exists(dir / "figures" / "acquisition.gp"));
}

TEST(Plot, Table2RendersTheCostTraces) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path dir = scratch("plot_table2");
  const Outcome r = run("table2 --noise 10 --repeat 1 --plot " + quoted(dir), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "table2_cost.png");
}

TEST(Plot, MontecarloRendersTheErrorHistograms) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path dir = scratch("plot_montecarlo");
  const Outcome r = run("montecarlo --trials 30 --threads 1 --plot " + quoted(dir), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "montecarlo_errors.png");
}

TEST(Plot, ChamberRendersTheErrorAgainstTemperature) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path dir = scratch("plot_chamber");
  const Outcome r = run("chamber --runs 3 --plot " + quoted(dir), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "chamber_error.png");
  // Before and after at every temperature of the curve, -20 to 60 C every 2.5 C.
  const std::string data = slurp(dir / "chamber_error.dat");
  EXPECT_EQ(std::count(data.begin(), data.end(), '\n'), 33);
}

TEST(Plot, InUseRendersTheErrorAgainstTemperature) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path dir = scratch("plot_in_use");
  const Outcome r =
      run("chamber --in-use --cold 15 --warm 30 --cold-hold-min 1 --ramp-min 10 "
          "--warm-hold-min 1 --plot " +
              quoted(dir),
          dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "in_use_error.png");
  // Two blocks: the curve every 5 C over the sensor's temperatures rounded out to 5 C (15 C
  // ambient to 30 C plus 5 C of self-heating at a 15 min time constant, 2.75 C after 12 min:
  // 15..35 C, five lines), then a sample every 30 s of the 12 minutes, both ends (25 lines).
  const std::string data = slurp(dir / "in_use_error.dat");
  EXPECT_EQ(std::count(data.begin(), data.end(), '\n'), 5 + 2 + 25);
}

TEST(Plot, AnalyseRendersTheResidualsPerInterval) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not installed";
  const fs::path dir = scratch("plot_analyse");
  const fs::path file = dir / "stream.txt";
  ASSERT_EQ(run("stream --kind adc --repeat 2 --out " + quoted(file), dir).exit_code, 0);
  const Outcome r = run(
      "calibrate " + quoted(file) + " --kind adc --analyse --plot " + quoted(dir / "figures"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "figures" / "recording_residuals.png");
}

}  // namespace
