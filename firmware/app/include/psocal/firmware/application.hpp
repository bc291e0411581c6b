// The psocal firmware application: HAL-agnostic, driven by poll() with bounded work per call.
//
// Boot loads the stored calibration (two slots, CRC-checked) and either self-checks it at the
// first static pose or, with nothing valid stored or the calibrate strap asserted, starts a
// self-calibration. Calibrations run: collecting poses (guided: the status says which pose
// next) -> solving (one swarm or polish iteration per poll) -> a validated result awaiting
// commit (or committed at once when so configured) -> storing (the write stepped once per
// poll, so a flash erase never blocks one; the command's ack goes out when it ends) -> idle.
// A failed or aborted calibration never touches what is stored.
#pragma once

#include "psocal/calibrator.hpp"
#include "psocal/firmware/authoriser.hpp"
#include "psocal/firmware/calibration_store.hpp"
#include "psocal/firmware/in_use_learner.hpp"
#include "psocal/firmware/temperature_monitor.hpp"
#include "psocal/firmware/thermal_store.hpp"
#include "psocal/hal/can_link.hpp"
#include "psocal/hal/clock.hpp"
#include "psocal/hal/digital_io.hpp"
#include "psocal/hal/entropy_source.hpp"
#include "psocal/hal/pulse_source.hpp"
#include "psocal/hal/temperature_sensor.hpp"
#include "psocal/pose_set.hpp"
#include "psocal/protocol/codec.hpp"
#include "psocal/quality.hpp"
#include "psocal/static_detector.hpp"

#include <cstdint>

namespace psocal::firmware {

/// Where the counts come from.
enum class PulseInput : std::uint8_t {
  kCanFrames,    ///< Pulse frames from a front-end on the CAN bus.
  kPulseSource,  ///< A local hal::PulseSource (GPIO edge counter, ADC driver).
};

template <typename Scalar>
struct AppConfig {
  std::uint8_t node_id = 0;  ///< 0..15.
  PulseInput pulse_input = PulseInput::kCanFrames;
  hal::PulseKind can_pulse_kind = hal::PulseKind::kAccumulated;  ///< What pulse frames carry.
  std::uint32_t can_gate_us = 10000;  ///< Gate interval of the front-end's frames.
  NominalSensor<Scalar> nominal{};    ///< Data sheet: normalisation and search box.
  /// Thresholds; the detector's scale is the nominal's, its kind the pulse input's.
  DetectorTuning<Scalar> detector{};
  /// Separation, coverage; the pose set's scale, zero and gravity are the nominal's.
  PoseSetTuning<Scalar> pose_set{};
  CalibratorConfig<Scalar> calibrator{};  ///< Swarm and polish.
  QualityConfig<Scalar> quality{};        ///< Verdict thresholds.
  AuthConfig auth{};                      ///< Authorisation modes and rate limit.
  std::uint32_t unit_id = 0;              ///< The unit's identity (serial) every MAC covers.
  bool auto_commit = false;  ///< Commit passing CAN-triggered results at once, when the start
                             ///< was authorised (interlock or a response bound to it).
  bool auto_commit_self_calibration = true;        ///< Commit passing power-up self-calibrations.
  std::uint32_t pose_timeout_ms = 120000;          ///< Longest wait for the next new pose.
  std::uint32_t calibration_timeout_ms = 900000;   ///< Longest whole calibration.
  Scalar self_check_threshold_ug = Scalar(20000);  ///< | |f| - g | that flags suspect.
  bool in_use = false;                             ///< Collect chance static poses while idle.
  std::uint32_t in_use_holdout = 4;         ///< Held-out poses to judge a candidate on, >= 1.
  Scalar in_use_improvement = Scalar(0.8);  ///< Candidate RMS below this times active's wins.
  bool in_use_auto_commit = false;          ///< Commit a winning candidate without a command, when
                                            ///< the counts are local (kPulseSource) or the
                                            ///< interlock is asserted; otherwise it awaits kCommit.
  std::uint32_t status_period_ms = 100;     ///< Status frames while calibrating.
  std::uint32_t heartbeat_period_ms = 1000;    ///< Heartbeats otherwise.
  std::uint32_t force_decimation = 0;          ///< Send a force frame every N samples; 0: never.
  std::uint32_t temperature_period_ms = 1000;  ///< Read the sensor and send a temperature
                                               ///< frame this often (with a sensor); 0: never.
  std::uint32_t seed = 0;                      ///< Seeds the swarm (never the challenges).
  /// Power-up self-calibration and in-use candidates (no operator) use the outlier-robust fit.
  bool robust_unattended = true;
  /// Guided calibration uses the outlier-robust fit and asks again for the poses it rejects
  /// and for the poses of an ambiguous verdict (CalibrationResult::ambiguous_poses).
  bool robust_guided = true;
  std::uint8_t guided_reasks =
      2;  ///< Rounds of asking again (rejected, ambiguous), then it stands.
};

/// The platform the composition root hands in.
struct Platform {
  hal::Clock& clock;
  hal::CanLink& can;
  hal::DigitalIo& io;
  hal::Storage& storage;
  hal::PulseSource* pulses = nullptr;             ///< Needed for PulseInput::kPulseSource.
  hal::MessageAuthenticator* mac = nullptr;       ///< Needed for challenge-response.
  hal::EntropySource* entropy = nullptr;          ///< Challenges; needed for challenge-response.
  hal::TemperatureSensor* temperature = nullptr;  ///< The sensor's temperature; null: none.
  /// The thermal model's own two slots (beside the records, never the same medium area, at
  /// least kThermalRecordSize bytes each); null: no model, the record is applied as it is.
  hal::Storage* thermal_storage = nullptr;  ///< The thermal model's two slots; null: none.
};

/// Error counters; they only grow.
struct AppCounters {
  std::uint32_t frames_received = 0;   ///< All frames read from the bus.
  std::uint32_t frames_ignored = 0;    ///< Frames for other nodes or functions.
  std::uint32_t commands = 0;          ///< Commands answered.
  std::uint32_t nacks = 0;             ///< Commands answered with a code other than ok.
  std::uint32_t pulse_gaps = 0;        ///< Lost or out-of-order pulse frames seen.
  std::uint32_t pulse_overruns = 0;    ///< Overruns reported by a pulse source.
  std::uint32_t samples = 0;           ///< Count samples processed.
  std::uint32_t poses = 0;             ///< Static intervals found.
  std::uint32_t storage_failures = 0;  ///< Failed writes.
};

/// The checks start() applies to `config` on a platform whose pulse input gives counts of
/// `pulse_kind` (all but the platform's having a pulse source): kOk, kInvalidArgument, or the
/// first component's own error (the detector's, the pose set's, the swarm's). psocald's
/// configuration loader refuses with it what the unit would refuse.
template <typename Scalar>
Status validate(const AppConfig<Scalar>& config, hal::PulseKind pulse_kind);

template <typename Scalar>
class Application {
 public:
  explicit Application(const Platform& platform);
  Application(const Application&) = delete;
  Application& operator=(const Application&) = delete;

  /// Checks the configuration and boots. kInvalidArgument (and the core's codes) for a bad
  /// configuration, in which case the unit stays in kFault; storage problems are not
  /// errors here but reported through status flags and last_error().
  Status start(const AppConfig<Scalar>& config);
  /// One bounded slice of work: a few frames, a few samples, one solver iteration, the
  /// periodic frames and the LED.
  void poll();

  protocol::UnitState state() const { return state_; }
  /// True while work is stepped a poll at a time with nothing to wait for (a solve, a
  /// commit's or revert's model fit): a loop that sleeps between polls should poll again at
  /// once.
  bool working() const { return state_ == protocol::UnitState::kSolving || thermal_.refitting(); }
  /// StatusFlags of the unit now.
  std::uint8_t flags();
  /// The last failure, kOk when none.
  Status last_error() const { return last_error_; }
  /// True when a calibration is active (applied to counts).
  bool calibrated() const { return has_active_; }
  /// The calibration applied to counts (valid when calibrated()).
  const InverseModel<Scalar>& active() const { return active_; }
  const AppCounters& counters() const { return counters_; }
  /// The pose set being collected (for progress and guidance).
  const PoseSet<Scalar>& poses() const { return pose_set_; }
  /// The stored records.
  const CalibrationStore& store() const { return store_; }
  /// The stored thermal model.
  const ThermalStore& thermal_store() const { return thermal_; }
  /// True when active() is the thermal model at the last temperature read (not the record
  /// as stored), and whether that temperature lay outside the model's range (clipped there).
  bool model_applied() const { return model_applied_; }
  bool model_outside() const { return model_outside_; }
  /// True when a thermal model is stored but set aside: the active record is none of its
  /// points (a calibration without a temperature range, or one the model could not take,
  /// was committed over it), so the record is applied as it is.
  bool model_aside() const;

 private:
  /// Checks `config` and configures the detector, the pose set and the authoriser from it:
  /// kInvalidArgument, or the first component's own error.
  Status configure(const AppConfig<Scalar>& config);
  /// Loads the records and the thermal model; what fails is left in last_error_.
  void load_stored();
  /// The poll's step of the work: the running write's (or model fit's), then the solver's
  /// or the assessment's; without `heavy`, a record write's step only.
  void step_all_work(bool heavy);
  /// Reads up to kFramesPerPoll frames and, from a pulse source, kSamplesPerPoll samples,
  /// handling each; the number read.
  int read_input();
  /// Fails the calibration being collected with kTimeout once it, or its last pose, is overdue.
  void fail_on_timeout();
  /// Applies the temperature just read and sends it with the range and model flags.
  void report_temperature();
  void handle_frame(const hal::CanFrame& frame);
  void handle_command(const protocol::Frame& frame);
  void handle_response(const protocol::Frame& frame);
  /// Sends `ack`, or keeps it for when the write the command began ends (defer_ack_).
  void answer(const protocol::AckFrame& ack);
  /// Runs `command`; `authorised` when it may change what is stored or applied (the
  /// interlock is asserted, or a response bound to it was just verified).
  protocol::AckCode execute(const protocol::CommandFrame& command, bool authorised,
                            std::uint32_t& detail);
  /// kStartCalibration: begins collecting, the auto-commit bit honoured when `authorised`.
  protocol::AckCode start_calibration(const protocol::CommandFrame& command, bool authorised);
  /// kAbort: ends the open calibration (its pending result dropped), nothing stored.
  protocol::AckCode abort_calibration(bool authorised);
  /// kReadParameters: sends the active record's results (arg 0) or the commit target's (1).
  protocol::AckCode read_parameters(const protocol::CommandFrame& command);
  /// kCommit: stores the commit target (pending result or in-use candidate).
  protocol::AckCode commit_command(bool authorised);
  /// kRevert or kFactoryReset, while idle: begins the write.
  protocol::AckCode revert_or_reset(const protocol::CommandFrame& command, bool authorised);
  /// kAuthChallenge: sends a challenge bound to the named opcode; `detail` gets its counter.
  protocol::AckCode send_challenge(const protocol::CommandFrame& command, std::uint32_t& detail);
  /// The record a kCommit would store now (pending result or in-use candidate), or null.
  const CalibrationRecord* commit_target() const;
  /// What a response for `opcode` is bound to besides its arguments (see auth_message.hpp).
  void subject_of(protocol::Opcode opcode, std::uint8_t (&out)[protocol::kAuthSubjectSize]) const;
  /// The write counter the next stored record gets.
  std::uint32_t next_record_counter() const;
  /// What a challenge is bound to: the next record counter plus the model's write counter,
  /// so that any write (record or model) between challenge and response makes it stale.
  std::uint32_t binding_counter() const;
  protocol::Frame result_frame(const CalibrationRecord& record, std::uint8_t item,
                               bool latest_result = false) const;
  void handle_sample(const hal::PulseSample& sample);
  void handle_pose(const PoseObservation<Scalar>& pose);
  void handle_in_use_pose(const PoseObservation<Scalar>& pose);
  /// Widens the pose set's temperature range with the reading now (reset when it is empty).
  void note_pose_temperature();
  void begin_collecting(bool self_calibration, bool auto_commit);
  /// Starts judging whether the pose set suffices (a step a poll); `full`: the set had no
  /// room for the last pose, so an insufficient set fails the run; `candidate`: for an
  /// in-use candidate.
  void begin_check(bool full, bool candidate);
  void end_check();
  /// One bounded step of work_ (the sufficiency check, the problem's set, the assessment).
  void step_work();
  /// Sets problem_ from the pose set (a step a poll), then starts the calibrator.
  void begin_problem();
  void end_problem(Status status);
  // The calibrator configuration: config.calibrator, robust as robust_unattended or
  // robust_guided say.
  CalibratorConfig<Scalar> solver_config(bool unattended) const;
  /// The solver ended: the result's assessment starts (a step a poll).
  void begin_finishing();
  /// The assessment ended with `status`: the verdict, results frames, the auto-commit.
  void finish_solving(Status status);
  void fail(Status status);
  protocol::AckCode commit(const CalibrationRecord& record);
  /// An authorised revert: the model follows the records (the reverted calibration's point
  /// out, the restored record's in), written before the record's revert.
  protocol::AckCode revert();
  /// True when a model is stored and the active record is one of its points: the model is
  /// applied in place of the record (at a temperature read).
  bool model_agrees() const;
  /// True when a model area is present and what it holds is known (a failed load retried);
  /// present but unreadable sets last_error_ to kStorageFailed.
  bool model_readable();
  /// What a running store write is for.
  enum class StoreJob : std::uint8_t {
    kCommit,
    kRevert,
    kFactoryReset,
    kEraseModel,       ///< The model's erase after a factory reset's.
    kExtendModel,      ///< A self-calibration beyond the model's range: the model only.
    kModelThenRecord,  ///< The model with the committed calibration in it, then the record.
    kModelThenRevert,  ///< The model following a revert (written or erased), then the revert.
    kRefit,            ///< The model's fit before its write (refit_ says which), a step a poll.
  };
  /// The fits of a commit's or revert's model, run a step a poll before anything is written
  /// (ThermalStore::begin_refit()); each is a refit_stored() of the one-shot forms they stand
  /// for (extend(), single_point_model(), without()), in the same order, so the model
  /// written is the one those give.
  enum class Refit : std::uint8_t {
    kNone,
    kExtend,           ///< The stored model with the committed calibration placed in it.
    kFirstBefore,      ///< The first model: the record it replaces alone, then kFirstBoth.
    kFirstBoth,        ///< The replaced record's point and the committed calibration's.
    kFirstAlone,       ///< The committed calibration alone (no point before it, or it failed).
    kRevertWithout,    ///< The model without the reverted calibration, then kRevertReturning.
    kRevertReturning,  ///< The model with the record the revert makes active again.
  };
  /// Starts fit `refit` of `record`'s points; the job `then` writes its result. A fit that
  /// cannot start goes on as refit_failed() says.
  protocol::AckCode begin_refit(Refit refit, const ThermalRecord& record, StoreJob then);
  /// Enters the kRefit job for fit `refit` the store began with `begun`.
  protocol::AckCode refit_started(Refit refit, StoreJob then, Status begun);
  /// One step of the running fit; at its end the next fit or the write starts.
  protocol::AckCode step_refit();
  /// The fit that ran ended with kOk: the next fit, or the write of its result.
  protocol::AckCode refit_done();
  /// The fit ended with `status`, nothing written: a first model falls back to the committed
  /// calibration alone, a commit stores its record alone (as when the model cannot take it),
  /// a revert is refused.
  protocol::AckCode refit_failed(Status status);
  /// kFirstAlone of the calibration being committed (chained_).
  protocol::AckCode first_alone();
  /// An authorised abort while a fit runs: the fit dropped, nothing written, the commit or
  /// revert waiting for it refused (its ack kBadState), the run's result discarded.
  void abort_refit();
  /// Enters kStoring for the write `begun` (the store's begin_* outcome) and steps it once;
  /// a write that ends at once is answered at once, otherwise its ack waits (defer_ack_).
  protocol::AckCode begin_storing(StoreJob job, Status begun);
  /// One bounded step of the running write; its outcome when it ended, else kOk and defer_ack_.
  protocol::AckCode step_storing();
  /// True for the jobs that fit or write the thermal model (heavy steps: see poll()).
  static bool model_job(StoreJob job);
  /// The end of a failed write: counted, the state and the output back to what is stored;
  /// kStorageError.
  protocol::AckCode fail_storing(StoreJob job, Status status);
  protocol::AckCode end_storing(StoreJob job, Status status);
  void activate(const CalibrationRecord& record);
  /// The inverse model of `record`, when it describes the configured sensor.
  bool applicable_inverse(const CalibrationRecord& record, InverseModel<Scalar>& out) const;
  /// With a stored model the active record is a point of (model_agrees()) and a temperature
  /// read: applies the model at that temperature (clipped to its range) in place of the
  /// record. A model that does not agree is not applied: the record applies as it is.
  void apply_temperature();
  void send_periodic();
  void send_status();
  /// Items 0-9 of `record`; item 10 is certificate_ for the latest result, else "none".
  void send_results(const CalibrationRecord& record, bool latest_result = false);
  void send(const protocol::Frame& frame);
  void drive_led();
  /// A calibration run has begun and not ended: collecting, solving, or its result awaiting
  /// commit. Status frames (not heartbeats) go out, and kAbort applies.
  bool calibration_open() const;
  /// Collecting, solving or storing: kStartCalibration is answered kBusy, and so is a kCommit
  /// with nothing to commit yet.
  bool collecting_solving_or_storing() const;

  Platform platform_;
  AppConfig<Scalar> config_{};
  CalibrationStore store_;
  Authoriser auth_;
  StaticDetector<Scalar> detector_{};
  PoseSet<Scalar> pose_set_{};
  CalibrationProblem<Scalar> problem_{};
  Calibrator<Scalar> calibrator_{};
  /// Work around the solver that a poll does one bounded step of (each poll at most one).
  enum class SolverWork : std::uint8_t {
    kNone,
    kCheckingPoses,   ///< sufficiency_: does the pose set suffice?
    kSettingProblem,  ///< problem_.step_set(): the poses' observability check.
    kAssessing,       ///< quality_: the result's quality.
    kFinishing,       ///< finish_solving(finishing_status_): the verdict, frames, commit.
  };
  SolverWork work_ = SolverWork::kNone;
  bool work_full_ = false;       // the check began on a full set: insufficient fails the run
  bool work_candidate_ = false;  // the work is for an in-use candidate
  std::uint32_t work_seed_ = 0;  // the seed the calibrator starts with
  Status finishing_status_ = Status::kOk;  // the assessment's outcome, for kFinishing
  SufficiencyCheck<Scalar> sufficiency_{};
  QualityWork<Scalar> quality_{};
  protocol::UnitState state_ = protocol::UnitState::kBoot;
  StoreJob store_job_ = StoreJob::kCommit;
  Refit refit_ = Refit::kNone;  ///< The fit a kRefit job runs.
  bool work_deferred_ = false;  ///< The last poll read input and left its work step to this one.
  StoreJob refit_then_ = StoreJob::kCommit;  ///< The job that writes its result.
  bool defer_ack_ = false;                   ///< The command just run answers when its write ends.
  bool ack_waiting_ = false;                 ///< waiting_ack_ goes out when the write ends.
  protocol::AckFrame waiting_ack_{};
  Status last_error_ = Status::kOk;
  AppCounters counters_{};
  std::uint64_t now_us_ = 0;
  std::uint64_t boot_us_ = 0;
  std::uint64_t calibration_started_us_ = 0;
  std::uint64_t last_progress_us_ = 0;
  std::uint64_t next_periodic_us_ = 0;
  bool self_calibration_ = false;
  std::uint8_t reasks_ = 0;  // rounds of asking again for rejected poses in this calibration
  bool auto_commit_run_ = false;
  bool self_check_pending_ = false;
  bool suspect_ = false;
  bool has_active_ = false;
  InverseModel<Scalar> active_{};
  bool has_pending_ = false;
  CalibrationRecord pending_{};
  protocol::ResultFrame certificate_{};  ///< Certificate frame of the latest result.
  InUseLearner<Scalar> in_use_{};        ///< In-use mode: the candidate and its held-out score.
  std::uint32_t poses_seen_ = 0;
  bool have_pulse_sequence_ = false;
  std::uint32_t pulse_sequence_ = 0;
  std::uint32_t force_countdown_ = 0;
  std::uint8_t status_counter_ = 0;
  bool accumulated_ = true;  // counts are per gate (pulse counter), not levels
  bool led_ = false;
  bool led_known_ = false;
  // Temperature: the sensor, the range the pose set was collected over, the active one's.
  TemperatureMonitor temperature_;
  TemperatureRange pose_temperatures_{};
  TemperatureRange active_temperatures_{};
  // The thermal model: stored beside the records, applied at the temperature read.
  ThermalStore thermal_;
  bool model_applied_ = false;
  bool model_outside_ = false;
  /// The record a commit stores: second, after its model (kModelThenRecord), or alone when
  /// the model cannot take it; its point is what a commit's fits place.
  CalibrationRecord chained_{};
  protocol::ModelChange model_change_ = protocol::ModelChange::kRefitted;  ///< Of the write.
  /// Sends the thermal model frame: what the model write just ended changed.
  void send_model_change(bool record_kept);
};

}  // namespace psocal::firmware
