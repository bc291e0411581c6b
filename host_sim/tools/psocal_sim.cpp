// psocal-sim: the seed paper's simulations (Table 2, and Monte Carlo over random sensors) run
// against the psocal core.
#include "acquisition_commands.hpp"
#include "commands.hpp"

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <thread>

int main(int argc, char** argv) {
  using namespace psocal::sim::tool;
  CLI::App app{"Simulated calibration of a triaxial pulse-output accelerometer"};
  app.require_subcommand(1);

  Table2Options table2;
  CLI::App* table2_cmd = app.add_subcommand(
      "table2",
      "The paper's Table 2 sensor on the 12-position schedule, solved by Newton iteration, the "
      "swarm alone and the swarm with the Levenberg-Marquardt polish. Solve times are the best "
      "of --repeat runs (std::chrono::steady_clock).");
  table2_cmd->add_option("--noise", table2.noise, "White noise per 1 s gate, counts")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  table2_cmd->add_option("--seed", table2.seed, "Seed of the noise, counter phases and swarm")
      ->capture_default_str();
  table2_cmd->add_flag("--quantise", table2.quantise,
                       "Count whole pulses per gate (default: ideal real-valued rates)");
  table2_cmd
      ->add_option("--pose-error", table2.orientation_error_deg,
                   "Bound on the pose orientation errors, degrees")
      ->check(CLI::Range(0.0, 90.0))
      ->capture_default_str();
  table2_cmd->add_option("--repeat", table2.repetitions, "Timing: best of this many solves")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  table2_cmd->add_flag("--json", table2.json, "Print one JSON object instead of the table");
  table2_cmd->add_option("--plot", table2.plot_dir,
                         "Render the cost against iteration of every method into this directory");

  MonteCarloOptions montecarlo;
  montecarlo.threads = std::thread::hardware_concurrency();
  if (montecarlo.threads == 0) montecarlo.threads = 1;
  CLI::App* montecarlo_cmd = app.add_subcommand(
      "montecarlo",
      "Random true sensors (scale +-10 %, misalignment +-1 deg, bias +-50 mg, noise 0-500 "
      "micro-g, pose errors up to 10 deg), each calibrated by every method. Trial i is seeded "
      "from seed + i, so results do not depend on the thread count; times are per solve.");
  montecarlo_cmd->add_option("--trials", montecarlo.trials, "Number of random sensors")
      ->required()
      ->check(CLI::PositiveNumber);
  montecarlo_cmd->add_option("--seed", montecarlo.seed, "Seed of the whole run")
      ->capture_default_str();
  montecarlo_cmd->add_option("--threads", montecarlo.threads, "Worker threads")
      ->check(CLI::Range(1u, 1024u))
      ->capture_default_str();
  montecarlo_cmd->add_flag("--no-quantise{false}", montecarlo.quantise,
                           "Ideal real-valued rates instead of whole pulses per gate");
  montecarlo_cmd
      ->add_option("--pso-iterations", montecarlo.pso_max_iterations,
                   "Swarm-only method: iteration budget (also the inertia schedule length)")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  montecarlo_cmd
      ->add_option("--pso-stagnation", montecarlo.pso_stagnation_iterations,
                   "Swarm-only method: stop after this many iterations without a 0.1 % gain")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  montecarlo_cmd
      ->add_option("--many-starts", montecarlo.many_starts,
                   "Polishes from random starts that each certified result must not be beaten by")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  montecarlo_cmd->add_flag("--outliers", montecarlo.outliers,
                           "The robust fit against one or two corrupted poses among 12-24");
  montecarlo_cmd->add_flag("--json", montecarlo.json, "Print one JSON object instead of the table");
  montecarlo_cmd->add_option("--plot", montecarlo.plot_dir,
                             "Render histograms of the errors over sqrt(CRB) into this directory");

  AcquisitionCommands acquisition(app);

  FirmwareOptions firmware;
  CLI::App* firmware_cmd = app.add_subcommand(
      "firmware",
      "The firmware application end to end on the simulated HAL: boot on blank storage "
      "(power-up self-calibration), a CAN-triggered recalibration with challenge-response "
      "authorisation and commit, then a power cycle. Prints the bus traffic as candump does; "
      "exit status 0 only when every step succeeded.");
  firmware_cmd->add_option("--node", firmware.node, "The unit's node id")
      ->check(CLI::Range(0u, 15u))
      ->capture_default_str();
  firmware_cmd->add_option("--seed", firmware.seed, "Seed of the sensor noise and the unit")
      ->capture_default_str();
  firmware_cmd
      ->add_option("--noise-ug", firmware.noise_ug,
                   "White noise of each 10 ms gate reading, micro-g")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  firmware_cmd->add_option("--log", firmware.log_path,
                           "Write every frame to FILE in candump -l format (canplayer replays it)");
  firmware_cmd->add_flag("--json", firmware.json, "Print a JSON summary instead of the traffic");
  firmware_cmd->add_flag("--quiet-pulses", firmware.quiet_pulses,
                         "Leave out the summary lines of pulse frames");
  firmware_cmd->add_flag("--all-frames", firmware.all_frames,
                         "Show every frame (pulse, status and heartbeat frames included)");

  BusOptions bus;
  CLI::App* bus_cmd = app.add_subcommand(
      "bus",
      "Sixteen units (or --units) calibrating at once on one simulated CAN bus, each with its "
      "own front-end and fixture: every result checked, frames lost counted, the exact bus "
      "load (stuff bits included) at 500 kbit/s and 1 Mbit/s, and units per bus by pulse rate.");
  bus_cmd->add_option("--units", bus.units, "Units, node ids 0..units-1")
      ->check(CLI::Range(1u, 16u))
      ->capture_default_str();
  bus_cmd->add_option("--gate-us", bus.gate_us, "Gate of every front-end, microseconds")
      ->check(CLI::Range(500u, 1000000u))
      ->capture_default_str();
  bus_cmd->add_option("--seed", bus.seed, "Seed of the sensors and their noise")
      ->capture_default_str();
  bus_cmd->add_option("--noise-ug", bus.noise_ug, "White noise of each 10 ms gate reading, micro-g")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  bus_cmd->add_flag("--json", bus.json, "Print a JSON report");

  std::string busload_log;
  CLI::App* busload_cmd =
      app.add_subcommand("busload",
                         "The bus load a candump -l log records, at 500 kbit/s and 1 Mbit/s (exact "
                         "frame lengths, stuff bits included)");
  busload_cmd->add_option("log", busload_log, "candump -l log")->required();

  ChamberOptions chamber;
  CLI::App* chamber_cmd = app.add_subcommand(
      "chamber",
      "A sensor whose bias and scale drift linearly with temperature, calibrated at chamber "
      "setpoints -20..60 C; the thermal model fitted; the applied calibration's norm error "
      "across the range against one record at 25 C and against the noise-limited error; and a "
      "self-calibration added to the model or replacing the record. Exit status 3 when the "
      "model's worst error exceeds twice the noise-limited one.");
  chamber_cmd->add_option("--bias-ug-per-k", chamber.bias_ug_per_k, "Bias drift, micro-g/K")
      ->capture_default_str();
  chamber_cmd->add_option("--scale-ppm-per-k", chamber.scale_ppm_per_k, "Scale drift, ppm/K")
      ->capture_default_str();
  chamber_cmd->add_option("--noise-ug", chamber.noise_ug, "White noise per pose reading, micro-g")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  chamber_cmd->add_option("--runs", chamber.runs, "Chamber runs (noise draws)")
      ->check(CLI::Range(2, 100000))
      ->capture_default_str();
  chamber_cmd
      ->add_option("--self-cal", chamber.self_cal_c, "Temperature of the self-calibration, C")
      ->capture_default_str();
  chamber_cmd->add_option("--seed", chamber.seed, "Seed of the whole run")->capture_default_str();
  chamber_cmd->add_flag("--bic", chamber.bic, "Choose the orders by BIC (default: held-out)");
  chamber_cmd->add_flag("--unit", chamber.unit,
                        "The firmware unit instead, with no model stored at first: calibrated "
                        "at each --unit-at temperature in turn (power-up self-calibration, then "
                        "authorised CAN calibrations), it builds its own model");
  chamber_cmd->add_option("--unit-at", chamber.unit_at, "Calibration temperatures of --unit, C")
      ->capture_default_str();
  chamber_cmd->add_flag("--in-use", chamber.in_use,
                        "The firmware unit in service instead: a factory record at 25 C, then "
                        "powered on in the cold, warming up while moved by chance through static "
                        "poses, with in-use learning and auto-commit on local counts");
  chamber_cmd->add_option("--cold", chamber.cold_c, "--in-use: ambient at power-on, C")
      ->capture_default_str();
  chamber_cmd
      ->add_option("--cold-hold-min", chamber.cold_hold_min,
                   "--in-use: minutes the cold ambient is held")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  chamber_cmd->add_option("--warm", chamber.warm_c, "--in-use: ambient at the end of the ramp, C")
      ->capture_default_str();
  chamber_cmd->add_option("--ramp-min", chamber.ramp_min, "--in-use: minutes of the ramp")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  chamber_cmd
      ->add_option("--warm-hold-min", chamber.warm_hold_min,
                   "--in-use: minutes the warm ambient is held")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  chamber_cmd->add_flag("--json", chamber.json, "Print one JSON object instead of the text");
  chamber_cmd->add_option("--plot", chamber.plot_dir,
                          "Render the norm error against temperature into this directory");

  CLI11_PARSE(app, argc, argv);
  try {
    if (firmware_cmd->parsed()) return run_firmware(firmware, std::cout);
    if (bus_cmd->parsed()) return run_bus(bus, std::cout);
    if (busload_cmd->parsed()) return run_busload(busload_log, std::cout);
    if (table2_cmd->parsed()) return run_table2(table2, std::cout);
    if (chamber_cmd->parsed()) return run_chamber(chamber, std::cout);
    if (acquisition.parsed()) return acquisition.run(std::cout);
    return montecarlo.outliers ? run_outlier_montecarlo(montecarlo, std::cout)
                               : run_montecarlo(montecarlo, std::cout);
  } catch (const std::exception& e) {
    std::cerr << "psocal-sim: " << e.what() << '\n';
    return 1;
  }
}
