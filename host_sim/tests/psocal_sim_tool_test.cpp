// psocal-sim as a user runs it: the JSON reports parse, hold the documented keys, and show
// the results the documentation claims.
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

namespace {

using Json = nlohmann::json;

// Runs psocal-sim with `arguments` and parses its standard output.
Json run(const std::string& arguments) {
  const std::string command = std::string(PSOCAL_SIM_EXECUTABLE) + " " + arguments;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) throw std::runtime_error("cannot run " + command);
  std::string output;
  std::array<char, 4096> buffer{};
  for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe.get())) > 0;) {
    output.append(buffer.data(), n);
  }
  return Json::parse(output);
}

void expect_model(const Json& model) {
  ASSERT_TRUE(model.is_object());
  for (const char* key : {"Ka", "K"}) {
    ASSERT_EQ(model.at(key).size(), 3u) << key;
    for (const Json& row : model.at(key)) EXPECT_EQ(row.size(), 3u) << key;
  }
  EXPECT_EQ(model.at("Da").size(), 3u);
  EXPECT_EQ(model.at("f0").size(), 3u);
  // Canonical gauge: the lower triangle of Ka is zero by construction.
  EXPECT_EQ(model["Ka"][1][0].get<double>(), 0.0);
  EXPECT_EQ(model["Ka"][2][0].get<double>(), 0.0);
  EXPECT_EQ(model["Ka"][2][1].get<double>(), 0.0);
}

const Json* find_method(const Json& report, const std::string& name) {
  for (const Json& m : report.at("methods")) {
    if (m.at("name") == name) return &m;
  }
  return nullptr;
}

TEST(PsocalSimTable2, JsonHasTheDocumentedKeysAndPsoLmIsExact) {
  const Json report = run("table2 --json --repeat 1");
  expect_model(report.at("truth"));
  ASSERT_EQ(report.at("methods").size(), 5u);
  for (const char* name : {"newton", "pso", "pso_lm", "closed_form", "cf_lm"}) {
    const Json* m = find_method(report, name);
    ASSERT_NE(m, nullptr) << name;
    for (const char* key : {"status", "max_rel_err", "cost", "evaluations", "solve_us"}) {
      EXPECT_TRUE(m->contains(key)) << name << " lacks " << key;
    }
    expect_model(m->at("params"));
  }
  EXPECT_EQ(find_method(report, "newton")->at("jacobian_rank"), 9);
  const Json& pso_lm = *find_method(report, "pso_lm");
  EXPECT_EQ(pso_lm.at("status"), "ok");
  EXPECT_LT(pso_lm.at("max_rel_err").get<double>(), 1e-9);
}

TEST(PsocalSimMonteCarlo, PsoLmSucceedsOnRandomSensors) {
  const Json report = run("montecarlo --trials 200 --json");
  EXPECT_EQ(report.at("trials"), 200);
  const Json* pso_lm = find_method(report, "pso_lm");
  ASSERT_NE(pso_lm, nullptr);
  EXPECT_GE(pso_lm->at("success_rate").get<double>(), 0.99);
  for (const Json& m : report.at("methods")) {
    EXPECT_EQ(m.at("trials"), 200);
    for (const char* key : {"median", "p95", "max"}) EXPECT_TRUE(m.at("max_rel_err").contains(key));
    EXPECT_TRUE(m.contains("evaluations_mean"));
    EXPECT_TRUE(m.contains("solve_us_mean"));
  }
}

TEST(PsocalSimMonteCarlo, GuidedReAsksRecoverWhatTheSinglePassCannotName) {
  // 500 outlier trials (about 0.5 s): the guided flow names at least as many as the single
  // pass and reaches the 99 % target; clean trials are seldom asked again.
  const Json report = run("montecarlo --outliers --trials 500 --seed 3 --json");
  const Json& guided = report.at("guided");
  const double single = report.at("corrupted_named_rate").get<double>();
  EXPECT_LT(single, 0.99) << "the twelve-position ties: the single pass cannot name them all";
  EXPECT_GE(guided.at("corrupted_named_rate").get<double>(), 0.99);
  EXPECT_GE(guided.at("within_4_sigma_rate").get<double>(), 0.99);
  EXPECT_GT(report.at("ambiguous_rate").get<double>(), 0.0);
  EXPECT_LE(guided.at("clean_asked_again_rate").get<double>(), 0.02);
  EXPECT_LE(guided.at("clean_wrongly_rejected_rate").get<double>(), 0.01);
  EXPECT_GT(guided.at("poses_asked_again_per_corrupted_trial").get<double>(), 1.0);
}

TEST(PsocalSimMonteCarlo, ResultsDoNotDependOnTheThreadCount) {
  Json one = run("montecarlo --trials 60 --seed 5 --threads 1 --json");
  Json three = run("montecarlo --trials 60 --seed 5 --threads 3 --json");
  for (Json* report : {&one, &three}) {
    for (Json& m : report->at("methods")) m.erase("solve_us_mean");  // wall time varies
  }
  EXPECT_EQ(one, three);
}

}  // namespace

namespace {

// Issue 15 item 7 at a few runs: the model within twice the noise-limited error over its
// range, the single record far outside it, and a 0 C self-calibration that leaves 25 C as it
// was when it extends the model but not when it replaces the record.
TEST(PsocalSimChamber, TheModelHoldsTheNoiseLimitAcrossTheRangeAndASelfCalDoesNotSpoilIt) {
  const Json report = run("chamber --runs 6 --json");
  const double limit = report.at("noise_limited_ug").get<double>();
  EXPECT_GT(limit, 10.0);
  EXPECT_LT(limit, 200.0);
  EXPECT_LE(report.at("worst_after_ug").get<double>(), 2.0 * limit);
  EXPECT_GT(report.at("worst_before_ug").get<double>(), 20.0 * limit);
  const Json& curve = report.at("curve");
  ASSERT_GE(curve.size(), 30u);
  EXPECT_EQ(curve.front().at("t_c").get<double>(), -20.0);
  EXPECT_EQ(curve.back().at("t_c").get<double>(), 60.0);
  const Json& self = report.at("self_calibration");
  EXPECT_LE(self.at("extended_ug").get<double>(), 1.25 * self.at("model_ug").get<double>());
  EXPECT_GT(self.at("replaced_ug").get<double>(), 10.0 * limit);
  // The scale diagonals drift linearly: most runs choose order 1 for them.
  for (const char* name : {"K11", "K22", "K33", "Dox", "Doy", "Doz"}) {
    EXPECT_GE(report.at("order_counts").at(name).at(1).get<int>(), 4) << name;
  }
}

// The firmware unit with no model stored, calibrated at 25, 0, 50, -20 and 60 C in turn:
// the first commit writes its first model (one point, every order 0: the 25 C record applied
// everywhere, off by the drift's 50 ug/K times 45 K at -20 C), each later commit extends it,
// and with all five points the calibration it applies is right across -20..60 C.
TEST(PsocalSimChamber, AUnitWithNoModelBuildsItsOwnFromItsCalibrations) {
  const Json report = run("chamber --unit --json");
  const Json& stages = report.at("stages");
  ASSERT_EQ(stages.size(), 5u);
  const Json& evaluation = report.at("settings").at("evaluation_c");
  for (std::size_t k = 0; k < stages.size(); ++k) {
    const Json& stage = stages[k];
    EXPECT_EQ(stage.at("record").get<int>(), static_cast<int>(k + 1));
    EXPECT_EQ(stage.at("points").get<int>(), static_cast<int>(k + 1));
    EXPECT_EQ(stage.at("change").get<std::string>(), k == 0 ? "created" : "extended") << k;
    // At its own calibration temperature the unit is right after each commit.
    for (std::size_t i = 0; i < evaluation.size(); ++i) {
      if (evaluation[i].get<double>() == stage.at("t_c").get<double>()) {
        EXPECT_LT(stage.at("error_ug")[i].get<double>(), 20.0) << k;
      }
    }
  }
  for (const Json& order : stages[0].at("orders")) EXPECT_EQ(order.get<int>(), 0);
  EXPECT_GT(stages[0].at("error_ug")[0].get<double>(), 0.9 * 50.0 * 45.0) << "-20 C, 25 C record";
  const Json& last = stages.back();
  EXPECT_NEAR(last.at("range_c")[0].get<double>(), -20.0, 0.1);
  EXPECT_NEAR(last.at("range_c")[1].get<double>(), 60.0, 0.1);
  EXPECT_LT(last.at("worst_ug").get<double>(), 50.0);
}

// A unit in service, short: its factory record at 25 C (a first model of one point), powered
// on at 15 C ambient warming to 45 C at 1 K/min, moved by chance through static poses with
// in-use learning and auto-commit on local counts. The candidates that win join the model,
// and at 45 C the model it ends with is far better than the factory record alone there.
TEST(PsocalSimChamber, AUnitInServiceFillsItsModelFromChancePosesWhileWarmingUp) {
  const Json r =
      run("chamber --in-use --json --cold 15 --warm 45 --cold-hold-min 2 "
          "--ramp-min 30 --warm-hold-min 15");
  // Every candidate that passed was judged once (committed or lost), but the last may still
  // be judged when the run ends; none passes without a solve.
  const int passed = r.at("passed").get<int>();
  const int committed = r.at("committed").get<int>();
  const int lost = r.at("lost").get<int>();
  EXPECT_LE(passed, r.at("solves").get<int>());
  EXPECT_GE(committed + lost, passed - 1);
  EXPECT_LE(committed + lost, passed);
  ASSERT_GE(committed, 1);
  // The model grew from the factory's one point and reaches the warm end.
  EXPECT_EQ(r.at("model_start").at("points").get<int>(), 1);
  EXPECT_GT(r.at("model_end").at("points").get<int>(), 1);
  EXPECT_GT(r.at("model_end").at("range_c")[1].get<double>(), 40.0);
  // The noise limit of one calibration: the factory record's error at its own temperature,
  // pose means of >= 5 s of 100 ug gates (4.5 ug per axis) fitted over 12 or more poses.
  // At 45 C the factory record is off by the drift (50 ug/K and 30 ppm/K over 20 K: about
  // 1000 ug); the learnt model must be within 20 times the noise limit and a fifth of that.
  double noise_limit = NAN, factory_45 = NAN, learnt_45 = NAN;
  for (const Json& p : r.at("curve")) {
    if (p.at("t_c").get<double>() == 25.0) noise_limit = p.at("factory_ug").get<double>();
    if (p.at("t_c").get<double>() == 45.0) {
      factory_45 = p.at("factory_ug").get<double>();
      learnt_45 = p.at("end_ug").get<double>();
    }
  }
  ASSERT_FALSE(std::isnan(noise_limit) || std::isnan(factory_45) || std::isnan(learnt_45));
  EXPECT_LT(noise_limit, 20.0);
  EXPECT_GT(factory_45, 0.9 * 50.0 * 20.0) << "the drift over 20 K";
  EXPECT_LT(learnt_45, 20.0 * noise_limit);
  EXPECT_LT(learnt_45, factory_45 / 5.0);
}

}  // namespace
