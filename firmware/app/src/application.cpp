#include "psocal/firmware/application.hpp"

#include "psocal/firmware/certificate_frame.hpp"
#include "psocal/firmware/record_model.hpp"
#include "psocal/protocol/hal_frames.hpp"
#include "psocal/schedule.hpp"

#include <algorithm>
#include <cmath>

namespace psocal::firmware {

using protocol::AckCode;
using protocol::Opcode;
using protocol::to_hal;
using protocol::to_protocol;
using protocol::UnitState;

namespace {

// Bounds of one poll(): enough to keep up with a 1 kHz front-end at a 1 kHz poll rate while
// a slow loop still returns in bounded time (a pulse sample costs the static detector about
// 5,800 instructions on the Cortex-M4F, docs/footprint.md).
constexpr int kFramesPerPoll = 4;
constexpr int kSamplesPerPoll = 4;
// Units of the "next pose" search of the guidance per poll (pose_set.hpp): held poses summed
// (about 1,700 instructions each on the Cortex-M4F) or schedule poses weighed (about 5,200).
constexpr std::size_t kNextPoseCandidatesPerPoll = 2;

std::uint64_t ms(std::uint32_t milliseconds) { return std::uint64_t{milliseconds} * 1000u; }

}  // namespace

template <typename Scalar>
Application<Scalar>::Application(const Platform& platform)
    : platform_(platform),
      store_(platform.storage),
      auth_(platform.io, platform.mac, platform.entropy),
      temperature_(platform.temperature),
      thermal_(platform.thermal_storage) {}

template <typename Scalar>
Status Application<Scalar>::start(const AppConfig<Scalar>& config) {
  state_ = UnitState::kFault;
  const Status status = configure(config);
  if (status != Status::kOk) return last_error_ = status;

  now_us_ = platform_.clock.now_us();
  boot_us_ = now_us_;
  next_periodic_us_ = now_us_;
  last_error_ = Status::kOk;
  state_ = UnitState::kBoot;

  load_stored();
  if (store_.has_active()) activate(store_.active());
  bool strap = false;
  const bool strap_read =
      platform_.io.read(hal::LineRole::kCalibrateStrap, strap) == hal::Result::kOk;
  if (!has_active_ || (strap_read && strap)) {
    begin_collecting(true, config.auto_commit_self_calibration);
  } else {
    self_check_pending_ = true;
    state_ = UnitState::kIdle;
  }
  drive_led();
  return Status::kOk;
}

namespace {

// The detector and the pose set read counts as the nominal sensor and the pulse input give
// them; the application's configuration tunes only their thresholds.
template <typename Scalar>
DetectorConfig<Scalar> detector_config_of(const AppConfig<Scalar>& config, hal::PulseKind kind) {
  DetectorConfig<Scalar> detector;
  static_cast<DetectorTuning<Scalar>&>(detector) = config.detector;
  detector.scale = config.nominal.scale;
  detector.kind =
      kind == hal::PulseKind::kAccumulated ? SampleKind::kAccumulated : SampleKind::kLevel;
  return detector;
}
template <typename Scalar>
PoseSetConfig<Scalar> pose_set_config_of(const AppConfig<Scalar>& config) {
  PoseSetConfig<Scalar> poses;
  static_cast<PoseSetTuning<Scalar>&>(poses) = config.pose_set;
  poses.scale = config.nominal.scale;
  poses.zero_g = config.nominal.zero_g;
  poses.gravity = config.nominal.gravity;
  return poses;
}

}  // namespace

template <typename Scalar>
Status validate(const AppConfig<Scalar>& config, hal::PulseKind pulse_kind) {
  if (config.node_id > protocol::kMaxNodeId || config.can_gate_us == 0 ||
      config.status_period_ms == 0 || config.heartbeat_period_ms == 0 ||
      config.in_use_holdout == 0 || !(config.in_use_improvement > Scalar(0))) {
    return Status::kInvalidArgument;
  }
  Status status = validate(detector_config_of(config, pulse_kind));
  if (status == Status::kOk) status = validate(pose_set_config_of(config));
  if (status == Status::kOk) status = validate(config.calibrator.swarm);
  return status;
}

template <typename Scalar>
Status Application<Scalar>::configure(const AppConfig<Scalar>& config) {
  const bool from_source = config.pulse_input == PulseInput::kPulseSource;
  if (from_source && platform_.pulses == nullptr) return Status::kInvalidArgument;
  const hal::PulseKind kind = from_source ? platform_.pulses->kind() : config.can_pulse_kind;
  Status status = validate(config, kind);
  if (status != Status::kOk) return status;
  config_ = config;
  accumulated_ = kind == hal::PulseKind::kAccumulated;
  status = detector_.configure(detector_config_of(config, kind));
  if (status == Status::kOk) status = pose_set_.configure(pose_set_config_of(config));
  if (status != Status::kOk) return status;  // validate() checked both: not reached
  auth_.configure(config.auth, config.node_id, config.unit_id);
  return Status::kOk;
}

template <typename Scalar>
void Application<Scalar>::load_stored() {
  const Status loaded = store_.load();
  if (loaded != Status::kOk) last_error_ = loaded;
  if (store_.corrupt_slots() > 0) last_error_ = Status::kCorruptRecord;
  if (thermal_.present()) {
    const Status model = thermal_.load();
    if (model != Status::kOk) last_error_ = model;
    if (thermal_.corrupt_slots() > 0) {
      last_error_ = thermal_.last_fault() != ThermalFault::kNone ? Status::kInvalidThermalModel
                                                                 : Status::kCorruptRecord;
    }
  }
}

template <typename Scalar>
bool Application<Scalar>::calibration_open() const {
  return state_ == UnitState::kCollecting || state_ == UnitState::kSolving ||
         state_ == UnitState::kAwaitingCommit;
}

template <typename Scalar>
bool Application<Scalar>::collecting_solving_or_storing() const {
  return state_ == UnitState::kCollecting || state_ == UnitState::kSolving ||
         state_ == UnitState::kStoring;
}

template <typename Scalar>
std::uint8_t Application<Scalar>::flags() {
  std::uint8_t f = 0;
  if (has_active_) f |= protocol::kFlagCalibrationValid;
  if (suspect_) f |= protocol::kFlagSuspect;
  if (auth_.interlocked()) f |= protocol::kFlagUnlocked;
  if (in_use_.has_candidate()) f |= protocol::kFlagCandidateReady;
  if (has_pending_) f |= protocol::kFlagResultPending;
  return f;
}

template <typename Scalar>
void Application<Scalar>::poll() {
  if (state_ == UnitState::kFault) return;
  now_us_ = platform_.clock.now_us();

  // One bound for the whole poll: the frames and samples read (about 5,800 instructions
  // each) and a step of the heavy work (a solver step, up to about 45,000; a model fit's, or
  // a model write's, whose last step reads the 1.2 KiB record back) do not share a poll. A
  // record write's steps are light and keep their poll: a command's write that ends at once
  // is acked in the poll that read it. A poll that read input leaves the work's step to the next,
  // which reads none; the link's ring holds what arrives meanwhile (input is read at least
  // every other poll, up to kFramesPerPoll frames each time).
  const int inputs = work_deferred_ ? 0 : read_input();
  const bool model_storing = state_ == UnitState::kStoring && model_job(store_job_);
  const bool work_waiting = model_storing || work_ != SolverWork::kNone ||
                            state_ == UnitState::kSolving || in_use_.solving();
  work_deferred_ = inputs > 0 && work_waiting;
  step_all_work(!work_deferred_);
  if (state_ == UnitState::kCollecting) fail_on_timeout();
  if (state_ == UnitState::kCollecting) pose_set_.advance_next_pose(kNextPoseCandidatesPerPoll);
  send_periodic();
  if (temperature_.poll(now_us_, config_.temperature_period_ms)) report_temperature();
  drive_led();
  platform_.can.flush();
}

template <typename Scalar>
int Application<Scalar>::read_input() {
  int inputs = 0;
  hal::CanFrame frame;
  for (int i = 0; i < kFramesPerPoll && platform_.can.receive(frame); ++i) {
    handle_frame(frame);
    ++inputs;
  }
  if (config_.pulse_input == PulseInput::kPulseSource) {
    hal::PulseSample sample;
    for (int i = 0; i < kSamplesPerPoll; ++i) {
      const hal::PulseRead read = platform_.pulses->poll(sample);
      if (read == hal::PulseRead::kNone) break;
      if (read == hal::PulseRead::kOverrun) ++counters_.pulse_overruns;
      handle_sample(sample);
      ++inputs;
    }
  }
  return inputs;
}

template <typename Scalar>
void Application<Scalar>::fail_on_timeout() {
  if (now_us_ - calibration_started_us_ > ms(config_.calibration_timeout_ms) ||
      now_us_ - last_progress_us_ > ms(config_.pose_timeout_ms)) {
    fail(Status::kTimeout);
  }
}

template <typename Scalar>
void Application<Scalar>::report_temperature() {
  apply_temperature();
  TemperatureRange range{};
  if (model_applied_) {
    range.min_c = static_cast<float>(thermal_.active().model.min_c);
    range.max_c = static_cast<float>(thermal_.active().model.max_c);
  } else if (has_active_) {
    range = active_temperatures_;
  }
  protocol::TemperatureFrame reading = temperature_.frame(range);
  if (model_applied_) reading.flags |= protocol::kTemperatureModelApplied;
  if (model_aside()) reading.flags |= protocol::kTemperatureModelAside;
  send(protocol::encode(reading, config_.node_id));
}

template <typename Scalar>
bool Application<Scalar>::model_job(StoreJob job) {
  return job == StoreJob::kRefit || job == StoreJob::kEraseModel || job == StoreJob::kExtendModel ||
         job == StoreJob::kModelThenRecord || job == StoreJob::kModelThenRevert;
}

template <typename Scalar>
void Application<Scalar>::step_all_work(bool heavy) {
  if (state_ == UnitState::kStoring && (heavy || !model_job(store_job_))) {
    defer_ack_ = false;
    const AckCode code = step_storing();
    if (!defer_ack_ && ack_waiting_) {
      ack_waiting_ = false;
      waiting_ack_.code = code;
      if (code != AckCode::kOk) ++counters_.nacks;
      send(protocol::encode(waiting_ack_, config_.node_id));
    }
    defer_ack_ = false;
  }
  if (!heavy) return;
  if (work_ != SolverWork::kNone) {
    step_work();
  } else if (state_ == UnitState::kSolving || in_use_.solving()) {
    const CalibrationPhase phase = calibrator_.step();
    if (phase == CalibrationPhase::kDone || phase == CalibrationPhase::kFailed) begin_finishing();
  }
}

template <typename Scalar>
void Application<Scalar>::handle_frame(const hal::CanFrame& frame) {
  ++counters_.frames_received;
  const protocol::Frame f = to_protocol(frame);
  if (protocol::node_of(f.id) != config_.node_id || frame.id > 0x7FFu) {
    ++counters_.frames_ignored;
    return;
  }
  const std::uint8_t function = protocol::function_of(f.id);
  if (function == static_cast<std::uint8_t>(protocol::Function::kCommand)) {
    handle_command(f);
  } else if (function == static_cast<std::uint8_t>(protocol::Function::kAuthResponse)) {
    handle_response(f);
  } else if (function == static_cast<std::uint8_t>(protocol::Function::kPulse) &&
             config_.pulse_input == PulseInput::kCanFrames) {
    protocol::PulseFrame pulse;
    if (protocol::decode(f, pulse) != protocol::DecodeError::kOk) {
      ++counters_.frames_ignored;
      return;
    }
    // Widen the 10-bit wire sequence; any step other than +1 is a gap (or reordering) and
    // reaches the detector as one.
    std::uint32_t sequence = pulse.sequence;
    if (have_pulse_sequence_) {
      const std::uint32_t step = (pulse.sequence - pulse_sequence_) & 0x3FFu;
      sequence = pulse_sequence_ + (step == 0 ? 0x400u : step);
      if (step != 1) ++counters_.pulse_gaps;
    }
    have_pulse_sequence_ = true;
    pulse_sequence_ = sequence;
    hal::PulseSample sample;
    for (int a = 0; a < 3; ++a) sample.counts[a] = pulse.counts[a];
    sample.interval_us = config_.can_gate_us;
    sample.sequence = sequence;
    handle_sample(sample);
  } else {
    ++counters_.frames_ignored;
  }
}

template <typename Scalar>
void Application<Scalar>::handle_command(const protocol::Frame& f) {
  ++counters_.commands;
  protocol::AckFrame ack;
  ack.opcode = static_cast<Opcode>(f.length > 0 ? f.data[0] : 0);
  ack.tag = f.length > 1 ? f.data[1] : 0;
  protocol::CommandFrame command;
  const protocol::DecodeError error = protocol::decode(f, command);
  std::uint32_t detail = 0;
  defer_ack_ = false;
  if (error == protocol::DecodeError::kBadLength) {
    ack.code = AckCode::kBadLength;
  } else if (error != protocol::DecodeError::kOk) {
    ack.code = AckCode::kUnknownCommand;
  } else {
    ack.code = execute(command, auth_.interlocked(), detail);
  }
  ack.detail = detail;
  answer(ack);
}

template <typename Scalar>
void Application<Scalar>::handle_response(const protocol::Frame& f) {
  ++counters_.commands;
  protocol::AckFrame ack;
  ack.opcode = Opcode::kAuthChallenge;
  ack.tag = f.length > 0 ? f.data[0] : 0;
  protocol::AuthResponseFrame response;
  Opcode bound = Opcode::kAuthChallenge;
  std::uint32_t detail = 0;
  defer_ack_ = false;
  if (protocol::decode(f, response) != protocol::DecodeError::kOk) {
    ack.code = AckCode::kBadLength;
  } else if (!auth_.open(bound)) {
    ack.code = AckCode::kBadState;  // nothing was challenged, or it was answered already
  } else {
    ack.opcode = bound;
    std::uint8_t subject[protocol::kAuthSubjectSize];
    subject_of(bound, subject);
    protocol::CommandFrame command;
    ack.code = auth_.respond(now_us_, response, binding_counter(), subject, command);
    if (ack.code == AckCode::kOk) ack.code = execute(command, true, detail);
  }
  ack.detail = detail;
  answer(ack);
}

template <typename Scalar>
void Application<Scalar>::answer(const protocol::AckFrame& ack) {
  if (defer_ack_) {  // a write runs: the ack tells its outcome when it ends
    defer_ack_ = false;
    waiting_ack_ = ack;
    ack_waiting_ = true;
    return;
  }
  if (ack.code != AckCode::kOk) ++counters_.nacks;
  send(protocol::encode(ack, config_.node_id));
}

template <typename Scalar>
const CalibrationRecord* Application<Scalar>::commit_target() const {
  if (state_ == UnitState::kAwaitingCommit && has_pending_) return &pending_;
  if (state_ == UnitState::kIdle && in_use_.has_candidate()) return &in_use_.candidate();
  return nullptr;
}

template <typename Scalar>
void Application<Scalar>::subject_of(Opcode opcode,
                                     std::uint8_t (&out)[protocol::kAuthSubjectSize]) const {
  for (std::uint8_t& b : out) b = 0;
  const CalibrationRecord* record = opcode == Opcode::kCommit ? commit_target() : nullptr;
  if (record == nullptr) return;
  protocol::Frame frames[protocol::kResultItems];
  for (std::uint8_t item = 0; item < protocol::kResultItems; ++item) {
    frames[item] = result_frame(*record, item);
  }
  protocol::result_subject(frames, out);
}

template <typename Scalar>
std::uint32_t Application<Scalar>::next_record_counter() const {
  return store_.has_active() ? store_.active().write_counter + 1u : 1u;
}

template <typename Scalar>
std::uint32_t Application<Scalar>::binding_counter() const {
  return next_record_counter() + (thermal_.has_active() ? thermal_.active().write_counter : 0u);
}

template <typename Scalar>
AckCode Application<Scalar>::execute(const protocol::CommandFrame& c, bool authorised,
                                     std::uint32_t& detail) {
  switch (c.opcode) {
    case Opcode::kStartCalibration: return start_calibration(c, authorised);
    case Opcode::kAbort: return abort_calibration(authorised);
    case Opcode::kStatusRequest: send_status(); return AckCode::kOk;
    case Opcode::kReadParameters: return read_parameters(c);
    case Opcode::kCommit: return commit_command(authorised);
    case Opcode::kRevert:
    case Opcode::kFactoryReset: return revert_or_reset(c, authorised);
    case Opcode::kAuthChallenge: return send_challenge(c, detail);
  }
  return AckCode::kUnknownCommand;
}

template <typename Scalar>
AckCode Application<Scalar>::start_calibration(const protocol::CommandFrame& c, bool authorised) {
  if ((c.arg[0] & ~protocol::kStartAutoCommit) != 0) return AckCode::kBadArgument;
  if (collecting_solving_or_storing()) return AckCode::kBusy;
  const bool auto_requested = (c.arg[0] & protocol::kStartAutoCommit) != 0;
  // An auto-commit is a commit decided now; a new run discards the result awaiting one.
  if ((auto_requested || has_pending_) && !authorised) return AckCode::kNotAuthorised;
  begin_collecting(false, authorised && (config_.auto_commit || auto_requested));
  return AckCode::kOk;
}

template <typename Scalar>
AckCode Application<Scalar>::abort_calibration(bool authorised) {
  // A commit's or revert's fit may be aborted too: nothing has been written yet.
  const bool refitting = state_ == UnitState::kStoring && store_job_ == StoreJob::kRefit;
  if (!calibration_open() && !refitting) return AckCode::kBadState;
  if ((has_pending_ || self_calibration_) && !authorised) return AckCode::kNotAuthorised;
  if (refitting) abort_refit();
  calibrator_.abort();
  work_ = SolverWork::kNone;
  has_pending_ = false;
  pose_set_.clear();
  state_ = UnitState::kIdle;
  return AckCode::kOk;
}

template <typename Scalar>
AckCode Application<Scalar>::read_parameters(const protocol::CommandFrame& c) {
  if (c.arg[0] > 1) return AckCode::kBadArgument;
  if (c.arg[0] == 1) {  // what a commit would store: the pending result or the candidate
    const CalibrationRecord* target = commit_target();
    if (target == nullptr) return AckCode::kNoCalibration;
    send_results(*target, target == &pending_);  // a candidate has no certificate yet
    return AckCode::kOk;
  }
  if (!store_.has_active()) return AckCode::kNoCalibration;
  send_results(store_.active());
  return AckCode::kOk;
}

template <typename Scalar>
AckCode Application<Scalar>::commit_command(bool authorised) {
  const CalibrationRecord* record = commit_target();
  if (record == nullptr) {
    return collecting_solving_or_storing() ? AckCode::kBusy : AckCode::kNoCalibration;
  }
  if (!authorised) return AckCode::kNotAuthorised;
  const CalibrationRecord chosen = *record;
  return commit(chosen);
}

template <typename Scalar>
AckCode Application<Scalar>::revert_or_reset(const protocol::CommandFrame& c, bool authorised) {
  if (state_ != UnitState::kIdle) return AckCode::kBusy;
  if (c.opcode == Opcode::kRevert && !store_.has_previous()) return AckCode::kNoCalibration;
  if (!authorised) return AckCode::kNotAuthorised;
  if (c.opcode == Opcode::kRevert) return revert();
  return begin_storing(StoreJob::kFactoryReset, store_.begin_erase());
}

template <typename Scalar>
AckCode Application<Scalar>::send_challenge(const protocol::CommandFrame& c,
                                            std::uint32_t& detail) {
  protocol::AuthRequest request;
  request.opcode = static_cast<Opcode>(c.arg[0]);
  switch (request.opcode) {
    case Opcode::kStartCalibration:
    case Opcode::kAbort:
    case Opcode::kCommit:
    case Opcode::kRevert:
    case Opcode::kFactoryReset: break;
    default: return AckCode::kBadArgument;  // nothing else needs (or gets) authorising
  }
  for (std::size_t i = 0; i < protocol::kAuthArgBytes; ++i) request.args[i] = c.arg[1 + i];
  request.record_counter = binding_counter();
  subject_of(request.opcode, request.subject);
  protocol::AuthChallengeFrame challenge;
  challenge.tag = c.tag;
  const AckCode code = auth_.challenge(now_us_, request, challenge);
  if (code != AckCode::kOk) return code;
  send(protocol::encode(challenge, config_.node_id));
  detail = request.record_counter;
  return AckCode::kOk;
}

template <typename Scalar>
void Application<Scalar>::handle_sample(const hal::PulseSample& sample) {
  ++counters_.samples;
  CountSample s;
  for (int a = 0; a < 3; ++a) s.counts[a] = sample.counts[a];
  s.interval_us = sample.interval_us;
  s.sequence = sample.sequence;
  if (detector_.push(s) == DetectorEvent::kPose) handle_pose(detector_.pose());

  if (config_.force_decimation > 0 && has_active_ && sample.interval_us > 0) {
    if (force_countdown_ == 0) {
      force_countdown_ = config_.force_decimation;
      Vec3<Scalar> n(static_cast<Scalar>(s.counts[0]), static_cast<Scalar>(s.counts[1]),
                     static_cast<Scalar>(s.counts[2]));
      if (accumulated_) n /= static_cast<Scalar>(sample.interval_us) * Scalar(1e-6);
      const Vec3<Scalar> f = apply(active_, n);
      protocol::ForceFrame force;
      for (int a = 0; a < 3; ++a) force.f[a] = static_cast<double>(f(a));
      force.sequence = static_cast<std::uint16_t>(sample.sequence);
      send(protocol::encode(force, config_.node_id));
    }
    --force_countdown_;
  }
}

template <typename Scalar>
void Application<Scalar>::handle_pose(const PoseObservation<Scalar>& pose) {
  ++counters_.poses;
  if (state_ == UnitState::kCollecting) {
    ++poses_seen_;
    note_pose_temperature();
    PoseAdded what = PoseAdded::kKeptExisting;
    const Status status = pose_set_.add(pose, &what);
    if (status == Status::kOk && what != PoseAdded::kKeptExisting) last_progress_us_ = now_us_;
    if (status != Status::kOk && status != Status::kCapacityExceeded) last_error_ = status;
    // Sufficient: solve; a full set that is not fails the run.
    begin_check(status == Status::kCapacityExceeded, false);
    return;
  }
  if (state_ != UnitState::kIdle) return;
  if (self_check_pending_ && has_active_) {
    // Checked once, at the first static interval after boot; a drifted sensor is flagged,
    // never silently recalibrated.
    self_check_pending_ = false;
    const Scalar error_ug =
        std::abs(gravity_error_g(active_, pose.mean, config_.nominal.gravity)) * Scalar(1e6);
    suspect_ = !(error_ug <= config_.self_check_threshold_ug);
  }
  handle_in_use_pose(pose);
}

template <typename Scalar>
void Application<Scalar>::handle_in_use_pose(const PoseObservation<Scalar>& pose) {
  if (!config_.in_use || !has_active_ || in_use_.solving() ||
      work_ == SolverWork::kSettingProblem) {
    return;
  }
  if (in_use_.has_candidate()) {
    const CandidateVerdict verdict =
        in_use_.judge(active_, pose.mean, config_.nominal.gravity, config_.in_use_holdout,
                      config_.in_use_improvement);
    // Without auto-commit the candidate waits for kCommit however it is judged.
    if (verdict == CandidateVerdict::kJudging || !config_.in_use_auto_commit) return;
    if (verdict == CandidateVerdict::kBetter) {
      // Counts from the bus may be forged: then only the interlock lets it commit itself,
      // otherwise the winner waits for an authorised kCommit.
      if (config_.pulse_input == PulseInput::kPulseSource || auth_.interlocked()) {
        commit(in_use_.candidate());
      }
    } else {
      in_use_.discard();  // not better: start over
      pose_set_.clear();
    }
    return;
  }
  note_pose_temperature();
  if (pose_set_.add(pose) != Status::kOk) return;
  begin_check(false, true);  // sufficient: a candidate is solved
}

template <typename Scalar>
void Application<Scalar>::note_pose_temperature() {
  // The range covers every static pose offered to the set since it was last empty: the
  // poses it holds, and any it kept an earlier twin of.
  if (pose_set_.size() == 0) pose_temperatures_.reset();
  if (temperature_.valid()) pose_temperatures_.extend(temperature_.celsius());
}

template <typename Scalar>
void Application<Scalar>::begin_collecting(bool self_calibration, bool auto_commit) {
  self_calibration_ = self_calibration;
  reasks_ = 0;
  auto_commit_run_ = auto_commit;
  in_use_.reset();
  has_pending_ = false;
  calibrator_.abort();
  work_ = SolverWork::kNone;
  pose_set_.clear();
  detector_.reset();
  poses_seen_ = 0;
  calibration_started_us_ = now_us_;
  last_progress_us_ = now_us_;
  state_ = UnitState::kCollecting;
  next_periodic_us_ = now_us_;  // announce at once
}

template <typename Scalar>
void Application<Scalar>::begin_check(bool full, bool candidate) {
  work_full_ = full;
  work_candidate_ = candidate;
  work_seed_ = config_.seed + counters_.poses;
  sufficiency_.start(pose_set_);
  work_ = SolverWork::kCheckingPoses;  // its first step is this poll's (poll() steps work_)
}

template <typename Scalar>
void Application<Scalar>::end_check() {
  work_ = SolverWork::kNone;
  if (sufficiency_.sufficient()) return begin_problem();
  if (work_full_ && !work_candidate_) fail(Status::kCapacityExceeded);
}

template <typename Scalar>
void Application<Scalar>::step_work() {
  switch (work_) {
    case SolverWork::kNone: return;
    case SolverWork::kCheckingPoses:
      if (!sufficiency_.step()) end_check();
      return;
    case SolverWork::kSettingProblem: {
      const Status status = problem_.step_set();
      if (status != Status::kBusy) end_problem(status);
      return;
    }
    case SolverWork::kAssessing: {
      const Status status = quality_.step();
      if (status == Status::kBusy) return;
      finishing_status_ = status;
      work_ = SolverWork::kFinishing;  // the verdict's frames and commit: the next poll's
      return;
    }
    case SolverWork::kFinishing:
      work_ = SolverWork::kNone;
      return finish_solving(finishing_status_);
  }
}

template <typename Scalar>
void Application<Scalar>::begin_problem() {
  calibrator_.abort();
  if (!work_candidate_) state_ = UnitState::kSolving;
  const Status status = problem_.begin_set(pose_set_.means(), config_.nominal);
  if (status != Status::kBusy) return end_problem(status);
  work_ = SolverWork::kSettingProblem;
}

template <typename Scalar>
void Application<Scalar>::end_problem(Status status) {
  work_ = SolverWork::kNone;
  if (status == Status::kOk) {
    status = calibrator_.start(problem_, solver_config(work_candidate_ || self_calibration_),
                               work_seed_);
  }
  if (!work_candidate_) {
    if (status != Status::kOk) fail(status);
    return;
  }
  if (status != Status::kOk) {
    pose_set_.clear();
    return;
  }
  in_use_.begin_solving();
}

template <typename Scalar>
CalibratorConfig<Scalar> Application<Scalar>::solver_config(bool unattended) const {
  CalibratorConfig<Scalar> c = config_.calibrator;
  if (unattended ? config_.robust_unattended : config_.robust_guided) c.robust = true;
  return c;
}

template <typename Scalar>
void Application<Scalar>::begin_finishing() {
  const CalibrationResult<Scalar>& result = calibrator_.result();
  if (result.status != Status::kOk) return finish_solving(result.status);
  const Status status = quality_.start(calibrator_.fitted_problem(), result, config_.quality);
  if (status != Status::kBusy) return finish_solving(status);
  work_ = SolverWork::kAssessing;
}

template <typename Scalar>
void Application<Scalar>::finish_solving(Status status) {
  const bool candidate = in_use_.end_solving();
  const CalibrationResult<Scalar>& result = calibrator_.result();
  const QualityReport<Scalar>& quality = quality_.report();
  if (status == Status::kOk && !quality.pass()) status = Status::kQualityFailed;
  if (candidate) {
    if (status == Status::kOk) {
      in_use_.adopt(record_of(result, quality, pose_temperatures_), result.inverse);
    }
    pose_set_.clear();
    return;
  }
  // The poses to measure again: those the robust fit rejected (the unit moved or was bumped),
  // and every pose of a verdict the poses cannot decide (ambiguous_poses): fresh measurements
  // decide it.
  const std::uint32_t ask_again = result.rejected_poses | result.ambiguous_poses;
  if (!self_calibration_ && result.status == Status::kOk && ask_again != 0 &&
      reasks_ < config_.guided_reasks) {
    // The status frame's next pose points the operator at them.
    ++reasks_;
    pose_set_.remove(ask_again);
    last_progress_us_ = now_us_;
    state_ = UnitState::kCollecting;
    return;
  }
  certificate_ = certificate_frame(result);
  if (result.status == Status::kOk) {
    send_results(record_of(result, quality, pose_temperatures_), true);
  }
  if (status != Status::kOk) return fail(status);
  pending_ = record_of(result, quality, pose_temperatures_);
  has_pending_ = true;
  state_ = UnitState::kAwaitingCommit;
  if (auto_commit_run_) commit(pending_);
}

template <typename Scalar>
void Application<Scalar>::fail(Status status) {
  last_error_ = status;
  calibrator_.abort();
  work_ = SolverWork::kNone;
  has_pending_ = false;
  pose_set_.clear();
  state_ = UnitState::kIdle;
}

template <typename Scalar>
bool Application<Scalar>::model_agrees() const {
  return thermal_.has_active() && store_.has_active() && holds(thermal_.active(), store_.active());
}

template <typename Scalar>
bool Application<Scalar>::model_aside() const {
  return thermal_.has_active() && store_.has_active() && !model_agrees();
}

template <typename Scalar>
bool Application<Scalar>::model_readable() {
  if (!thermal_.present()) return false;
  if (thermal_.known() || thermal_.load() == Status::kOk) return true;
  last_error_ = Status::kStorageFailed;
  return false;
}

template <typename Scalar>
AckCode Application<Scalar>::commit(const CalibrationRecord& record) {
  if (!within_nominal(record, config_.nominal)) return AckCode::kBadArgument;
  // A calibration carrying its temperature becomes a point of the model (what the commit
  // changes in it), the first model when none is stored, written before the record (the
  // model applies only while the active record is one of its points, so a write torn
  // between the two applies what the records and the model then agree on). A power-up
  // self-calibration beyond the range of a model that applies extends the model only: the
  // factory record stays, a point of it. A calibration without a temperature range leaves
  // the model as it is, set aside while that record is active. The model's fit runs a step
  // a poll (begin_refit()) before anything is written.
  chained_ = record;
  ThermalRecordPoint point;
  if (point_of(record, point) && model_readable()) {
    // A model whose records are gone (a factory reset torn between the records' erase and
    // the model's) is no history of this unit's records: the first model replaces it.
    const bool orphan =
        thermal_.has_active() && store_.known() && !store_.has_active() && !store_.has_previous();
    if (!thermal_.has_active() || orphan) {
      model_change_ = protocol::ModelChange::kCreated;
      // Tref is the committed calibration's temperature; the record it replaces is a second
      // point when it carries its temperature range (a version-1 record does not), and is
      // replaced by the new one when within kThermalSameTemperatureC of it.
      ThermalRecord before;
      if (store_.has_active() && point_of(store_.active(), before.points[0])) {
        before.count = 1;
        before.model.reference_c = static_cast<double>(point.temperature_c);
        return begin_refit(Refit::kFirstBefore, before, StoreJob::kModelThenRecord);
      }
      return first_alone();
    }
    const ThermalModel<double>& model = thermal_.active().model;
    const double t_c = static_cast<double>(point.temperature_c);
    const bool beyond = t_c < model.min_c || t_c > model.max_c;
    model_change_ = beyond ? protocol::ModelChange::kExtended : protocol::ModelChange::kRefitted;
    const StoreJob then = beyond && self_calibration_ && has_pending_ && model_agrees()
                              ? StoreJob::kExtendModel
                              : StoreJob::kModelThenRecord;
    // extend() of the active record: the point placed in the store's copy of it.
    const Status placed = thermal_.begin_refit(ThermalStore::Edit::kPlace, point);
    if (placed == Status::kOk) return refit_started(Refit::kExtend, then, placed);
    last_error_ = placed;  // the model cannot take it: the record is stored as it would be
  }
  return begin_storing(StoreJob::kCommit, store_.begin_store(record));
}

template <typename Scalar>
AckCode Application<Scalar>::first_alone() {
  ThermalRecord alone;
  refit_ = Refit::kFirstAlone;
  if (!point_of(chained_, alone.points[0])) return refit_failed(Status::kBadState);
  alone.count = 1;
  alone.model.reference_c = static_cast<double>(alone.points[0].temperature_c);
  return begin_refit(Refit::kFirstAlone, alone, StoreJob::kModelThenRecord);
}

template <typename Scalar>
AckCode Application<Scalar>::revert() {
  // What is stored must be known before the model follows the records.
  if (!store_.known() && store_.load() != Status::kOk) {
    return end_storing(StoreJob::kRevert, Status::kStorageFailed);
  }
  if (!store_.has_previous()) return AckCode::kNoCalibration;
  // No model (or a model area still unreadable, said in last_error): the records alone.
  if (!model_readable() || !thermal_.has_active()) {
    return begin_storing(StoreJob::kRevert, store_.begin_revert());
  }
  // The model follows the records, written first as a commit's: the calibration reverted
  // leaves it, the record made active again joins it as a commit of it would (replacing a
  // point within kThermalSameTemperatureC). A model left without points is erased. Nothing
  // is rolled back: the model is written anew with a higher counter. Its fits run a step a
  // poll (begin_refit()) before anything is written.
  ThermalRecordPoint leaving;
  ThermalRecordPoint returning;
  bool empty = false;
  const std::size_t held = point_of(store_.active(), leaving) ? thermal_.matches(leaving) : 0;
  if (held > 0) {
    model_change_ = protocol::ModelChange::kReverted;
    if (held < thermal_.active().count) {  // without() leaves points: its refit
      return refit_started(Refit::kRevertWithout, StoreJob::kModelThenRevert,
                           thermal_.begin_refit(ThermalStore::Edit::kRemove, leaving));
    }
    empty = true;  // without() leaves none
  }
  if (point_of(store_.previous(), returning) && (empty || thermal_.matches(returning) == 0)) {
    model_change_ = protocol::ModelChange::kReverted;
    if (!empty) {  // extend() of the active record
      return refit_started(Refit::kRevertReturning, StoreJob::kModelThenRevert,
                           thermal_.begin_refit(ThermalStore::Edit::kPlace, returning));
    }
    // single_point_model() of the restored record, Tref kept.
    ThermalRecord alone;
    alone.points[0] = returning;
    alone.count = 1;
    alone.model.reference_c = thermal_.active().model.reference_c;
    return begin_refit(Refit::kRevertReturning, alone, StoreJob::kModelThenRevert);
  }
  if (!empty) return begin_storing(StoreJob::kRevert, store_.begin_revert());
  model_change_ = protocol::ModelChange::kErased;
  return begin_storing(StoreJob::kModelThenRevert, thermal_.begin_erase());
}

template <typename Scalar>
AckCode Application<Scalar>::begin_refit(Refit refit, const ThermalRecord& record, StoreJob then) {
  return refit_started(refit, then, thermal_.begin_refit(record));
}

template <typename Scalar>
AckCode Application<Scalar>::refit_started(Refit refit, StoreJob then, Status begun) {
  refit_ = refit;
  refit_then_ = then;
  if (begun != Status::kOk) return refit_failed(begun);
  // The fit's first step waits for the next poll: this one began it.
  store_job_ = StoreJob::kRefit;
  state_ = UnitState::kStoring;
  defer_ack_ = true;
  return AckCode::kOk;
}

template <typename Scalar>
AckCode Application<Scalar>::step_refit() {
  const Status status = thermal_.step_refit();
  if (status == Status::kBusy) {
    defer_ack_ = true;
    return AckCode::kOk;
  }
  return status == Status::kOk ? refit_done() : refit_failed(status);
}

template <typename Scalar>
AckCode Application<Scalar>::refit_done() {
  if (refit_ == Refit::kFirstBefore) {
    // extend() of the replaced record's model with the committed calibration.
    ThermalRecordPoint point;
    if (point_of(chained_, point)) {
      return refit_started(Refit::kFirstBoth, refit_then_,
                           thermal_.begin_refit(ThermalStore::Edit::kPlace, point));
    }
    return refit_failed(Status::kBadState);
  }
  if (refit_ == Refit::kRevertWithout) {
    // The restored record joins the model unless it is one of its points already.
    ThermalRecordPoint returning;
    if (point_of(store_.previous(), returning) && thermal_.matches(returning) == 0) {
      return refit_started(Refit::kRevertReturning, refit_then_,
                           thermal_.begin_refit(ThermalStore::Edit::kPlace, returning));
    }
  }
  refit_ = Refit::kNone;
  return begin_storing(refit_then_, thermal_.store_fitted());
}

template <typename Scalar>
AckCode Application<Scalar>::refit_failed(Status status) {
  thermal_.cancel_refit();
  const Refit failed = refit_;
  refit_ = Refit::kNone;
  switch (failed) {
    case Refit::kFirstBefore:
    case Refit::kFirstBoth: return first_alone();  // first_model()'s fallback
    case Refit::kExtend:
    case Refit::kFirstAlone:
      last_error_ = status;  // the model cannot take it: the record is stored as it would be
      return begin_storing(StoreJob::kCommit, store_.begin_store(chained_));
    case Refit::kNone:
    case Refit::kRevertWithout:
    case Refit::kRevertReturning: break;
  }
  last_error_ = status;  // the model cannot follow the revert: nothing is written
  state_ = UnitState::kIdle;
  return AckCode::kBadState;
}

template <typename Scalar>
void Application<Scalar>::abort_refit() {
  thermal_.cancel_refit();
  refit_ = Refit::kNone;
  if (ack_waiting_) {  // the commit or revert that waited for the fit: refused
    ack_waiting_ = false;
    waiting_ack_.code = AckCode::kBadState;
    ++counters_.nacks;
    send(protocol::encode(waiting_ack_, config_.node_id));
  }
}

template <typename Scalar>
AckCode Application<Scalar>::begin_storing(StoreJob job, Status begun) {
  if (begun != Status::kOk) return end_storing(job, begun);
  store_job_ = job;
  state_ = UnitState::kStoring;
  return step_storing();
}

template <typename Scalar>
AckCode Application<Scalar>::step_storing() {
  if (store_job_ == StoreJob::kRefit) return step_refit();
  const bool model = store_job_ == StoreJob::kEraseModel || store_job_ == StoreJob::kExtendModel ||
                     store_job_ == StoreJob::kModelThenRecord ||
                     store_job_ == StoreJob::kModelThenRevert;
  const Status status = model ? thermal_.step() : store_.step();
  if (status == Status::kBusy) {
    defer_ack_ = true;
    return AckCode::kOk;
  }
  return end_storing(store_job_, status);
}

template <typename Scalar>
AckCode Application<Scalar>::fail_storing(StoreJob job, Status status) {
  // Nothing is lost: the previous record is intact and a result still awaits a commit.
  ++counters_.storage_failures;
  last_error_ = status;
  const bool committing = job == StoreJob::kCommit || job == StoreJob::kExtendModel ||
                          job == StoreJob::kModelThenRecord;
  state_ = committing && has_pending_ ? UnitState::kAwaitingCommit : UnitState::kIdle;
  // The model may hold the new calibration already (written first), a torn revert leaves
  // the record it reverts to active (CalibrationStore), a failed model write re-read what
  // the model area holds: apply what is stored, the model when the active record is one
  // of its points.
  if (job != StoreJob::kFactoryReset && job != StoreJob::kEraseModel && store_.has_active()) {
    activate(store_.active());
  }
  if (job == StoreJob::kEraseModel) {  // the records are erased already
    has_active_ = false;
    model_applied_ = false;
  }
  return AckCode::kStorageError;
}

template <typename Scalar>
AckCode Application<Scalar>::end_storing(StoreJob job, Status status) {
  if (status != Status::kOk) return fail_storing(job, status);
  if (job == StoreJob::kExtendModel || job == StoreJob::kModelThenRecord ||
      job == StoreJob::kModelThenRevert) {
    send_model_change(job == StoreJob::kExtendModel);
  }
  if (job == StoreJob::kModelThenRecord) {
    return begin_storing(StoreJob::kCommit, store_.begin_store(chained_));
  }
  if (job == StoreJob::kModelThenRevert) {
    return begin_storing(StoreJob::kRevert, store_.begin_revert());
  }
  state_ = UnitState::kIdle;
  in_use_.discard();
  if (job == StoreJob::kFactoryReset || job == StoreJob::kEraseModel) {
    has_active_ = false;
    model_applied_ = false;
    suspect_ = false;
    // The model goes with the records it extends; the command's ack waits for both.
    if (job == StoreJob::kFactoryReset && thermal_.has_active()) {
      return begin_storing(StoreJob::kEraseModel, thermal_.begin_erase());
    }
    if (job == StoreJob::kEraseModel) {
      model_change_ = protocol::ModelChange::kErased;
      send_model_change(false);
    }
    return AckCode::kOk;
  }
  activate(store_.active());
  if (job == StoreJob::kCommit || job == StoreJob::kExtendModel) {
    has_pending_ = false;
    pose_set_.clear();
  }
  return AckCode::kOk;
}

template <typename Scalar>
bool Application<Scalar>::applicable_inverse(const CalibrationRecord& record,
                                             InverseModel<Scalar>& out) const {
  // A record is applied only when it describes the sensor the unit was configured for.
  return within_nominal(record, config_.nominal) && inverse_of(record, out) == Status::kOk;
}

template <typename Scalar>
void Application<Scalar>::activate(const CalibrationRecord& record) {
  InverseModel<Scalar> inverse;
  model_applied_ = false;
  model_outside_ = false;
  if (!applicable_inverse(record, inverse)) {
    has_active_ = false;
    last_error_ = Status::kCorruptRecord;
    return;
  }
  active_ = inverse;
  has_active_ = true;
  suspect_ = false;
  active_temperatures_.min_c = record.temperature_min_c;
  active_temperatures_.max_c = record.temperature_max_c;
  apply_temperature();
}

template <typename Scalar>
void Application<Scalar>::apply_temperature() {
  // The model refines a stored calibration it holds; with no record (never calibrated, or
  // reset), or an active record that is none of its points, it is not applied (the record
  // as it is), and without a reading what is applied stays as it is.
  if (!store_.has_active() || !has_active_) return;
  if (!model_agrees()) {
    if (model_applied_) activate(store_.active());
    return;
  }
  if (!temperature_.valid()) return;
  const ThermalEvaluation<double> at =
      evaluate(thermal_.active().model, static_cast<double>(temperature_.celsius()));
  CalibrationRecord record = store_.active();
  for (int k = 0; k < kRecordKaEntries; ++k) record.Ka[k] = at.value[k];
  for (int a = 0; a < 3; ++a) record.Da[a] = at.value[kRecordKaEntries + a];
  InverseModel<Scalar> inverse;
  if (!applicable_inverse(record, inverse)) {
    // The model says the sensor is not the one configured here: keep what is applied.
    last_error_ = Status::kInvalidThermalModel;
    return;
  }
  active_ = inverse;
  model_applied_ = true;
  model_outside_ = at.outside;
}

template <typename Scalar>
void Application<Scalar>::send_model_change(bool record_kept) {
  protocol::ThermalModelFrame m;
  m.change = model_change_;
  m.record_kept = record_kept;
  if (thermal_.has_active() && model_change_ != protocol::ModelChange::kErased) {
    const ThermalModel<double>& model = thermal_.active().model;
    m.min_c = model.min_c;
    m.max_c = model.max_c;
    m.points = model.points;
    for (int p = 0; p < kThermalParameters; ++p) m.order[p] = model.order[p];
  }
  send(protocol::encode(m, config_.node_id));
}

template <typename Scalar>
void Application<Scalar>::send(const protocol::Frame& frame) {
  platform_.can.send(to_hal(frame));
}

template <typename Scalar>
void Application<Scalar>::send_status() {
  protocol::StatusFrame s;
  s.state = state_;
  s.poses_seen = static_cast<std::uint8_t>(poses_seen_ > 255 ? 255 : poses_seen_);
  s.poses_accepted = static_cast<std::uint8_t>(pose_set_.size());
  s.next_pose = state_ == UnitState::kCollecting ? static_cast<std::uint8_t>(pose_set_.next_pose())
                                                 : std::uint8_t{0xFF};
  std::uint32_t progress = 0;
  if (state_ == UnitState::kCollecting) {
    // Collecting is the first half: covered schedule poses against the twelve.
    progress = 50u * pose_set_.covered_count() / static_cast<std::uint32_t>(kSchedulePoses);
  } else if (state_ == UnitState::kSolving) {
    progress = 50u + calibrator_.progress_percent() / 2u;
  } else if (state_ == UnitState::kAwaitingCommit) {
    progress = 100;
  }
  s.progress = static_cast<std::uint8_t>(progress);
  s.last_error = static_cast<std::uint8_t>(last_error_);
  s.flags = flags();
  s.counter = status_counter_++;
  send(protocol::encode(s, config_.node_id));
}

template <typename Scalar>
protocol::Frame Application<Scalar>::result_frame(const CalibrationRecord& record,
                                                  std::uint8_t item, bool latest_result) const {
  protocol::ResultFrame r;
  r.item = static_cast<protocol::ResultItem>(item);
  if (r.item == protocol::ResultItem::kCertificate) {
    if (latest_result) r = certificate_;  // a stored record keeps no certificate
    r.item = protocol::ResultItem::kCertificate;
  } else if (item < 6) {
    r.value = record.Ka[item];
    r.sigma = static_cast<double>(record.sigma_Ka[item]);
  } else if (item < 9) {
    r.value = record.Da[item - 6];
    r.sigma = static_cast<double>(record.sigma_Da[item - 6]);
  } else {
    r.value = static_cast<double>(record.residual_rms_ug);
    r.verdict = record.verdict;
    r.poses = record.poses;
  }
  return protocol::encode(r, config_.node_id);
}

template <typename Scalar>
void Application<Scalar>::send_results(const CalibrationRecord& record, bool latest_result) {
  for (std::uint8_t item = 0; item < protocol::kResultItems; ++item) {
    send(result_frame(record, item, latest_result));
  }
}

template <typename Scalar>
void Application<Scalar>::send_periodic() {
  if (now_us_ < next_periodic_us_) return;
  // A status frame while collecting names the next pose: it waits the poll or two its search
  // takes after the pose set changed.
  if (state_ == UnitState::kCollecting && !pose_set_.next_pose_known()) return;
  const bool open = calibration_open();
  next_periodic_us_ = now_us_ + ms(open ? config_.status_period_ms : config_.heartbeat_period_ms);
  if (open) return send_status();
  protocol::HeartbeatFrame h;
  h.state = state_;
  h.flags = flags();
  h.uptime_s = static_cast<std::uint32_t>((now_us_ - boot_us_) / 1000000u);
  h.record_counter =
      static_cast<std::uint16_t>(store_.has_active() ? store_.active().write_counter : 0u);
  send(protocol::encode(h, config_.node_id));
}

template <typename Scalar>
void Application<Scalar>::drive_led() {
  // Solid: calibrated and trusted. Fast blink: calibrating. Slow blink: awaiting commit.
  // Short flash once a second: no calibration, or a suspect one.
  const std::uint64_t t_ms = now_us_ / 1000u;
  bool on = false;
  switch (state_) {
    case UnitState::kCollecting:
    case UnitState::kSolving: on = (t_ms / 125u) % 2u == 0; break;
    case UnitState::kAwaitingCommit: on = (t_ms / 500u) % 2u == 0; break;
    case UnitState::kIdle:
    case UnitState::kStoring:
    case UnitState::kBoot: on = has_active_ && !suspect_ ? true : (t_ms % 1000u) < 100u; break;
    case UnitState::kFault: on = false; break;
  }
  if (led_known_ && on == led_) return;  // lines are written on change only
  led_known_ = platform_.io.write(hal::LineRole::kStatusLed, on) == hal::Result::kOk;
  led_ = on;
}

template Status validate(const AppConfig<float>&, hal::PulseKind);
template Status validate(const AppConfig<double>&, hal::PulseKind);
template class Application<float>;
template class Application<double>;

}  // namespace psocal::firmware
