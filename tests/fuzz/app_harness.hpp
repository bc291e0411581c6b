// The application harness of the app fuzz target and the soak: the whole firmware
// application on the HAL test doubles, driven by actions (pulse frames of a simulated sensor
// at the schedule poses, commands, raw frames, clock steps, interlock, authorisation, storage
// faults, power cycles), with the invariants checked after every poll (see app_fuzz.cpp).
#pragma once

#include "fuzz_support.hpp"
#include "pulse_accumulator.hpp"

#include "psocal/firmware/application.hpp"
#include "psocal/firmware/record_model.hpp"
#include "psocal/hal/doubles/can_link_spy.hpp"
#include "psocal/hal/doubles/clock_stub.hpp"
#include "psocal/hal/doubles/digital_io_stub.hpp"
#include "psocal/hal/doubles/storage_fake.hpp"
#include "psocal/protocol/hal_frames.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/table2.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>
#include <utility>

namespace psocal::firmware {
namespace fuzz_app {

using protocol::AckCode;
using protocol::Opcode;
using protocol::UnitState;

constexpr std::uint8_t kNode = 3;
constexpr std::uint32_t kGateUs = 10000;
// Work bounds of one poll (application.cpp reads at most 4 frames per poll; each command
// may answer with an ack and up to ten result frames; a finished solve sends ten results).
constexpr std::size_t kMaxFramesRead = 4;
constexpr std::size_t kMaxFramesSent =
    kMaxFramesRead * (1 + protocol::kResultItems) + protocol::kResultItems + 2;

AppConfig<double> fuzz_config() {
  AppConfig<double> c;
  c.node_id = kNode;
  c.can_gate_us = kGateUs;
  c.nominal.scale.setConstant(5.6e5);
  c.detector.window = 3;
  c.detector.min_dwell_s = 0.02;
  c.detector.max_dwell_s = 0.05;
  c.calibrator.swarm.max_iterations = 25;
  c.calibrator.swarm.schedule_iterations = 20;
  c.calibrator.swarm.stagnation_iterations = 8;
  c.calibrator.polish_config.max_iterations = 40;
  c.pose_timeout_ms = 3000;
  c.calibration_timeout_ms = 30000;
  // Status frames every 500 ms: each summarises the pose set (its information matrix's
  // eigenvalues), a quarter of an input's time at 100 ms under the sanitizers.
  c.status_period_ms = 500;
  c.heartbeat_period_ms = 1000;
  // Authorisation by the service interlock only: the harness knows when it is asserted.
  // (Challenge-response, bound to one command since the authorisation rework, is covered by
  // tests/firmware; driving it from here is still to do.)
  c.auth.modes = kAuthInterlock;
  c.auth.challenge_ms = 2000;
  c.auth.backoff_ms = 200;
  c.auth.max_backoff_ms = 1600;
  return c;
}
// Swarm (an iteration takes up to one poll per particle) + the polish (an accepted iteration
// in two polls), closed form and certificate of the first fit and of up to three robust
// refits + the outlier search + the observability check of the poses and of each refit's kept
// poses (four poses' information, then nine rotations a poll) + the result's assessment (the
// same, then its covariance and verdict) + the poll that finishes.
constexpr std::uint32_t kMaxSolvingPolls =
    (25 + 1) * static_cast<std::uint32_t>(kSwarmSize) + 4 * (2 * 40 + 8 + 3) + 1 +
    2 * static_cast<std::uint32_t>(kMaxPoses) + 16 +
    4 * static_cast<std::uint32_t>(CalibrationProblem<double>::kSetSteps) +
    static_cast<std::uint32_t>(QualityWork<double>::kSteps);

// Every field serialise() writes, bit for bit (so a NaN equals itself); compared after every
// poll, so without serialising (and its CRC) each time.
bool same_record(const CalibrationRecord& a, const CalibrationRecord& b) {
  return a.write_counter == b.write_counter && std::memcmp(a.Ka, b.Ka, sizeof a.Ka) == 0 &&
         std::memcmp(a.Da, b.Da, sizeof a.Da) == 0 &&
         std::memcmp(a.sigma_Ka, b.sigma_Ka, sizeof a.sigma_Ka) == 0 &&
         std::memcmp(a.sigma_Da, b.sigma_Da, sizeof a.sigma_Da) == 0 &&
         std::memcmp(&a.residual_rms_ug, &b.residual_rms_ug, sizeof a.residual_rms_ug) == 0 &&
         std::memcmp(&a.condition, &b.condition, sizeof a.condition) == 0 &&
         a.verdict == b.verdict && a.poses == b.poses;
}

struct Snapshot {
  bool stored = false;
  CalibrationRecord record{};
  bool applied = false;
  double model[12] = {};
  bool same_store(const Snapshot& o) const {
    return stored == o.stored && (!stored || same_record(record, o.record));
  }
  bool same_output(const Snapshot& o) const {
    return applied == o.applied && std::memcmp(model, o.model, sizeof model) == 0;
  }
  bool operator==(const Snapshot& o) const { return same_store(o) && same_output(o); }
};

bool counters_grew(const AppCounters& a, const AppCounters& b) {  // b is later
  return b.frames_received >= a.frames_received && b.frames_ignored >= a.frames_ignored &&
         b.commands >= a.commands && b.nacks >= a.nacks && b.pulse_gaps >= a.pulse_gaps &&
         b.pulse_overruns >= a.pulse_overruns && b.samples >= a.samples && b.poses >= a.poses &&
         b.storage_failures >= a.storage_failures;
}

bool is_for_us(const hal::CanFrame& f, protocol::Function function) {
  return f.id <= 0x7FFu && protocol::function_of(f.id) == static_cast<std::uint8_t>(function) &&
         protocol::node_of(f.id) == kNode;
}
// The requests the unit answers with one ack each: commands, and responses to a challenge
// (answered with the opcode they authorise, or kAuthChallenge when refused).
bool is_command_for_us(const hal::CanFrame& f) {
  return is_for_us(f, protocol::Function::kCommand) ||
         is_for_us(f, protocol::Function::kAuthResponse);
}
// Expected opcode of an answer to a challenge response: any (its tag is checked).
constexpr std::uint8_t kAnyOpcode = 0xFF;

class Harness {
 public:
  explicit Harness(fuzz::ByteReader& in) : in_(in) {}

  void boot() {
    can_.inbox.clear();
    // A power cycle loses the commands still queued and those whose answer waited for a
    // write: they are never answered. A write that runs stops with what has landed (a real
    // medium is not still busy with it after the unit restarts).
    expected_.clear();
    queued_commands_ = 0;
    storage_.power_cycle();
    app_.reset();
    app_.emplace(Platform{clock_, can_, io_, storage_, nullptr, nullptr});
    PSOCAL_FUZZ_CHECK(app_->start(config_) == Status::kOk, "start() refused the configuration");
    self_run_ = app_->state() == UnitState::kCollecting;
    auto_run_ = false;
    const bool reads_ok = !storage_.fail_reads;
    if (reads_ok && expected_store_known_ && unverified_write_ && !same_as_expected()) {
      // A write that landed but could not be read back: the boot may find it landed (the
      // next counter), or, for a factory reset, nothing; never an older record, but for the
      // one a revert torn meanwhile reverted to.
      PSOCAL_FUZZ_CHECK(app_->store().has_active() ? left_by_unverified(app_->store().active())
                                                   : unverified_erase_,
                        "after an unverified write the boot found neither record");
    } else if (reads_ok && expected_store_known_) {
      PSOCAL_FUZZ_CHECK(app_->store().has_active() == expected_store_.stored,
                        "after a power cycle the stored calibration is lost (or reappeared)");
      if (expected_store_.stored) {
        PSOCAL_FUZZ_CHECK(same_record(app_->store().active(), expected_store_.record),
                          "after a power cycle another record is active (rolled back)");
      }
    }
    if (app_->calibrated()) check_applied_in_bounds();
    last_ = snapshot();
    previous_.reset();
    if (app_->store().has_previous()) previous_ = app_->store().previous();
    if (reads_ok) {
      remember_store(last_);
      unverified_write_ = unverified_erase_ = false;
      unverified_revert_counter_.reset();
      torn_revert_previous_.reset();
    }
    counters_ = app_->counters();
  }

  /// Any slot contents before the first boot: erased, or raw bytes with a matching CRC.
  void fill_slots() {
    const std::uint8_t how = in_.u8();
    for (std::size_t slot = 0; slot < hal::kStorageSlots; ++slot) {
      if ((how >> slot & 1u) == 0) continue;
      std::uint8_t bytes[kRecordSize];
      in_.bytes(bytes, kRecordSize);
      const std::uint32_t crc = crc32(bytes, kRecordSize - 4);
      for (std::size_t i = 0; i < 4; ++i)
        bytes[kRecordSize - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
      std::memcpy(storage_.slots[slot].data(), bytes, kRecordSize);
    }
  }

  void run() {
    for (int step = 0; step < 400 && !in_.empty(); ++step) action(in_.u8());
    drain();
  }

  /// One action of a fuzz input: its first byte says which, the next ones its arguments.
  void action(std::uint8_t code) {
    switch (code % 12) {
      case 0:
      case 1:
      case 2: {  // gates at schedule pose k (the common case, so poses are easy to reach)
        const std::uint8_t arg = in_.u8();
        const int gates = 1 + (arg >> 4);
        for (int g = 0; g < gates; ++g) gate(arg % kSchedulePoses);
        break;
      }
      case 3: {  // a pulse frame with any counts and sequence
        protocol::PulseFrame p;
        for (auto& c : p.counts) c = static_cast<std::int32_t>(in_.u32() % (1u << 18)) - (1 << 17);
        p.sequence = static_cast<std::uint16_t>(in_.u16() & 0x3FFu);
        deliver(protocol::encode(p, kNode));
        poll(kGateUs / 1000u);
        break;
      }
      case 4: {  // a command with any opcode and arguments
        protocol::CommandFrame c;
        c.opcode = static_cast<Opcode>(in_.u8() % 12u);
        c.tag = in_.u8();
        c.arg[0] = in_.u8();
        if (c.opcode == Opcode::kAuthChallenge) in_.bytes(c.arg, 6);
        deliver(protocol::encode(c, kNode));
        if ((in_.u8() & 1) == 0) poll(1);
        break;
      }
      case 5: {  // a raw frame: any identifier (some of ours), length and payload
        hal::CanFrame f;
        const std::uint8_t kind = in_.u8();
        f.id = (kind & 1) ? (static_cast<std::uint32_t>(in_.u8() & 0x7Fu) << 4) | kNode
                          : static_cast<std::uint32_t>(in_.u16() & 0x1FFFu);
        f.length = static_cast<std::uint8_t>(in_.u8() % 9u);
        in_.bytes(f.data, f.length);
        deliver(f);
        if ((kind & 2) == 0) poll(1);
        break;
      }
      case 6:  // a clock step, up to about a minute, then a poll
        poll(static_cast<std::uint32_t>(in_.u16()));
        break;
      case 7:
        io_.interlock = !io_.interlock;
        poll(1);
        break;
      case 8: authorise(); break;
      case 9: {  // storage faults for what follows
        const std::uint8_t f = in_.u8();
        storage_.fail_writes = (f & 1) != 0;
        storage_.tear_at = (f & 2) ? static_cast<int>(in_.u8() % kRecordSize) : -1;
        storage_.fail_reads = (f & 4) != 0;
        break;
      }
      case 10:
        io_.strap = (in_.u8() & 1) != 0;
        boot();
        break;
      case 11: {  // a command the operator would send, with its arguments
        static constexpr Opcode kUseful[] = {
            Opcode::kStartCalibration, Opcode::kCommit, Opcode::kAbort,
            Opcode::kReadParameters,   Opcode::kRevert, Opcode::kFactoryReset};
        const std::uint8_t which = in_.u8();
        command(kUseful[which % 6], static_cast<std::uint8_t>((which >> 4) & 1));
        break;
      }
    }
  }

  void gate(std::size_t pose) {
    const Vec3<double> rate = predict(truth_, schedule_[pose]);
    protocol::PulseFrame p;
    pulses_.gate_us(rate, kGateUs, p.counts);
    p.sequence = static_cast<std::uint16_t>(sequence_++ & 0x3FFu);
    deliver(protocol::encode(p, kNode));
    poll(kGateUs / 1000u);
  }

  void deliver(const protocol::Frame& f) { deliver(protocol::to_hal(f)); }
  void deliver(const hal::CanFrame& f) {
    can_.inbox.push_back(f);
    if (is_for_us(f, protocol::Function::kCommand)) {
      expected_.push_back({f.length > 0 ? f.data[0] : std::uint8_t{0},
                           f.length > 1 ? f.data[1] : std::uint8_t{0},
                           f.length > 2 ? f.data[2] : std::uint8_t{0}});
      ++queued_commands_;
    } else if (is_for_us(f, protocol::Function::kAuthResponse)) {
      expected_.push_back({kAnyOpcode, f.length > 0 ? f.data[0] : std::uint8_t{0}, 0});
      ++queued_commands_;
    }
  }

  /// The operator's authorisation: the service interlock asserted for the next poll.
  void authorise() {
    io_.interlock = true;
    poll(1);
  }

  Snapshot snapshot() const {
    Snapshot s;
    s.stored = app_->store().has_active();
    if (s.stored) s.record = app_->store().active();
    s.applied = app_->calibrated();
    if (s.applied) {
      const auto& m = app_->active();
      for (int i = 0; i < 9; ++i) s.model[i] = m.K(i / 3, i % 3);
      for (int i = 0; i < 3; ++i) s.model[9 + i] = m.f0(i);
    }
    return s;
  }
  /// The counter of a record written after the expected one.
  std::uint32_t next_counter() const {
    return expected_store_.stored ? expected_store_.record.write_counter + 1u : 1u;
  }
  /// Whether a record found after an unverified write is one that write may have left: its
  /// own (the next counter, or the counter a revert took above the previous record's), or,
  /// for a revert that was torn, the previous record it reverted to.
  bool left_by_unverified(const CalibrationRecord& r) const {
    return r.write_counter == next_counter() || r.write_counter == unverified_revert_counter_ ||
           (torn_revert_previous_ && same_record(r, *torn_revert_previous_));
  }
  bool same_as_expected() const {
    return app_->store().has_active() == expected_store_.stored &&
           (!expected_store_.stored || same_record(app_->store().active(), expected_store_.record));
  }
  void remember_store(const Snapshot& s) {
    expected_store_known_ = true;
    expected_store_.stored = s.stored;
    expected_store_.record = s.record;
  }

  void check_applied_in_bounds() const {
    const auto& r = app_->store().active();
    const auto& n = config_.nominal;
    const double diag[3] = {r.Ka[firmware::ka_index(0, 0)], r.Ka[firmware::ka_index(1, 1)],
                            r.Ka[firmware::ka_index(2, 2)]};
    const double off[3] = {r.Ka[firmware::ka_index(0, 1)], r.Ka[firmware::ka_index(0, 2)],
                           r.Ka[firmware::ka_index(1, 2)]};
    bool ok = true;
    for (int a = 0; a < 3; ++a) {
      const double scale = n.scale(a);
      ok = ok && std::abs(diag[a] / scale - 1.0) <= 2 * n.scale_tolerance;
      ok = ok && std::abs(off[a]) <= 2 * n.cross_axis_bound * scale;
      ok = ok &&
           std::abs(r.Da[a] - n.zero_g(a)) <= 2 * n.bias_bound * scale * (1 + n.scale_tolerance);
    }
    for (float s : r.sigma_Ka) ok = ok && std::isfinite(s) && s >= 0;
    for (float s : r.sigma_Da) ok = ok && std::isfinite(s) && s >= 0;
    ok = ok && std::isfinite(r.residual_rms_ug) && std::isfinite(r.condition);
    PSOCAL_FUZZ_CHECK(ok, "applied a stored record outside the nominal sensor's bounds");
  }

  void poll(std::uint32_t advance_ms) {
    clock_.advance_ms(advance_ms);
    const bool self_run = self_run_ || auto_run_;
    const std::size_t inbox_before = can_.inbox.size();
    std::size_t commands_read = 0;
    for (std::size_t i = 0; i < inbox_before && i < kMaxFramesRead; ++i) {
      if (is_command_for_us(can_.inbox[i])) ++commands_read;
    }
    const std::size_t sent_before = can_.sent.size();
    const bool known_before = app_->store().known();
    const bool tear_pending = storage_.tear_at >= 0;
    app_->poll();
    const bool torn = tear_pending && storage_.tear_at < 0;  // a write of this poll was torn
    // A write whose read-back failed: the store no longer knows what the slot holds.
    const bool unverified = known_before && !app_->store().known() && storage_.fail_reads;
    unverified_write_ = unverified_write_ || unverified;

    // Work bound.
    const std::size_t read = inbox_before - can_.inbox.size();
    PSOCAL_FUZZ_CHECK(read <= kMaxFramesRead, "one poll read more frames than its bound");
    PSOCAL_FUZZ_CHECK(can_.sent.size() - sent_before <= kMaxFramesSent,
                      "one poll sent more frames than its bound");
    solving_polls_ = app_->state() == UnitState::kSolving ? solving_polls_ + 1 : 0;
    PSOCAL_FUZZ_CHECK(solving_polls_ <= kMaxSolvingPolls, "solving did not end in its poll bound");
    queued_commands_ -= commands_read;

    // Counters only grow, and count what was read.
    const AppCounters& c = app_->counters();
    PSOCAL_FUZZ_CHECK(counters_grew(counters_, c), "a counter decreased");
    PSOCAL_FUZZ_CHECK(c.frames_received - counters_.frames_received == read,
                      "frames_received does not count the frames read");
    counters_ = c;

    // Answers: exactly one per command, paired by opcode and tag as a host pairs them
    // (docs/can-protocol.md). Not necessarily in order: a command whose write runs is answered
    // when the write ends, and commands read meanwhile are answered at once.
    bool change_acked = false, reset_run = false, auto_started = false, torn_revert = false;
    for (std::size_t i = sent_before; i < can_.sent.size(); ++i) {
      const protocol::Frame f = protocol::to_protocol(can_.sent[i]);
      PSOCAL_FUZZ_CHECK(f.id <= 0x7FFu && protocol::node_of(f.id) == kNode,
                        "sent a frame for another node");
      protocol::AckFrame ack;
      if (protocol::decode(f, ack) != protocol::DecodeError::kOk) continue;
      const auto want = std::find_if(expected_.begin(), expected_.end(), [&](const auto& e) {
        return (e.opcode == kAnyOpcode || static_cast<std::uint8_t>(ack.opcode) == e.opcode) &&
               ack.tag == e.tag;
      });
      PSOCAL_FUZZ_CHECK(want != expected_.end(), "an answer to no outstanding command");
      const std::uint8_t arg0 = want->arg0;
      expected_.erase(want);
      if (ack.tag == tag_) last_ack_ = ack.code;
      if (ack.opcode == Opcode::kFactoryReset && unverified) unverified_erase_ = true;
      // A revert writes one above the previous record's counter where one above the active
      // one would not be newer (serial numbers half the range apart: docs/firmware.md).
      if (ack.opcode == Opcode::kRevert && unverified && previous_ &&
          static_cast<std::int32_t>(next_counter() - previous_->write_counter) <= 0) {
        unverified_revert_counter_ = previous_->write_counter + 1u;
      }
      // An authorised revert whose write failed: torn over the active slot, it may leave the
      // previous record active, which is what was asked for (docs/firmware.md).
      if (ack.opcode == Opcode::kRevert && ack.code == AckCode::kStorageError && io_.interlock) {
        torn_revert = true;
        // Torn while reads fail, the store cannot see that outcome until it reads again.
        if (torn && unverified && previous_) torn_revert_previous_ = *previous_;
      }
      if (ack.code != AckCode::kOk) continue;
      switch (ack.opcode) {
        case Opcode::kCommit:
        case Opcode::kRevert:
        case Opcode::kFactoryReset:
          PSOCAL_FUZZ_CHECK(io_.interlock, "ok to a calibration change without authorisation");
          change_acked = true;
          break;
        case Opcode::kStartCalibration:
          // An auto-committing start is the commit decided in advance (docs/security.md): it
          // is authorised when it is asked for, and its run may then commit on its own.
          PSOCAL_FUZZ_CHECK((arg0 & protocol::kStartAutoCommit) == 0 || io_.interlock,
                            "ok to an auto-committing start without authorisation");
          reset_run = true;
          auto_started = (arg0 & protocol::kStartAutoCommit) != 0;
          break;
        case Opcode::kAbort:
          reset_run = true;
          auto_started = false;
          break;
        default: break;
      }
    }

    // What is stored and applied changes only when authorised.
    const Snapshot now_state = snapshot();
    if (!(now_state == last_)) {
      const bool self_commit = self_run && !reset_run && now_state.stored;
      // A store that did not know its slots (a failed read) read them again, before a write:
      // what it holds is what the medium was known to hold (or, if no boot has read the
      // medium yet, what it holds), and nothing applied changed. Or it found the record of a
      // write that landed unverified (the next counter; a self-calibration's own or an
      // authorised commit's), which the unit may then apply, as the next boot would.
      const bool learned_unverified =
          unverified_write_ && now_state.stored && left_by_unverified(now_state.record);
      // After a write it could not read back, the store knows neither slot: it reports nothing
      // stored until it reads them again, while what is applied stays.
      const bool lost_track =
          unverified_write_ && !now_state.stored && now_state.same_output(last_);
      // Or, having read its slots again, it holds the record the medium was known to hold and
      // the unit applies it again, as the next boot would.
      const bool relearned =
          expected_store_known_ && now_state.stored && now_state.same_store(expected_store_);
      const bool reread = learned_unverified || lost_track || relearned ||
                          ((!expected_store_known_ || now_state.same_store(expected_store_)) &&
                           now_state.same_output(last_));
      // What it then applies anew must be within the nominal bounds; the calibration applied
      // before may stay while the store holds another (one the unit would not apply).
      if ((learned_unverified || relearned) && app_->calibrated() && !now_state.same_output(last_))
        check_applied_in_bounds();
      const bool reverted_anyway =
          torn_revert && previous_ && now_state.stored && same_record(now_state.record, *previous_);
      PSOCAL_FUZZ_CHECK(change_acked || self_commit || reread || reverted_anyway,
                        "what is stored or applied changed without an authorised command");
    }
    // A store blind after an unverified write tells nothing of the medium: the expectation
    // stays (the next boot may find that write's record or the one before it).
    const bool blind = unverified_write_ && !now_state.stored && !app_->store().known();
    if (!now_state.same_store(last_) && !blind) {
      remember_store(now_state);
      if (now_state.stored) ++commits_seen_;
    } else if (change_acked) {
      // An authorised change the snapshot cannot show: a factory reset while the store,
      // after a failed read at boot, already believed it held nothing.
      remember_store(now_state);
    }
    can_.sent.clear();  // checked; a long run keeps no history
    last_ = now_state;
    previous_.reset();
    if (app_->store().has_previous()) previous_ = app_->store().previous();
    // A run lasts while it collects, solves and writes its own commit: that write may end a
    // poll after the solve (a slot a torn write left corrupt is erased first).
    const bool run_goes_on =
        app_->state() == UnitState::kCollecting || app_->state() == UnitState::kSolving ||
        (app_->state() == UnitState::kStoring && (self_run_ || auto_run_) && !reset_run);
    if (reset_run || !run_goes_on) self_run_ = false;
    if (reset_run) auto_run_ = auto_started;
    if (!run_goes_on) auto_run_ = false;
  }

  // Lets the unit read what is queued, then every command must have had its answer.
  void drain() {
    for (int i = 0; i < 64 && !can_.inbox.empty(); ++i) poll(1);
    PSOCAL_FUZZ_CHECK(can_.inbox.empty(), "frames left unread");
    PSOCAL_FUZZ_CHECK(expected_.empty(), "a command without an answer");
    if (std::getenv("PSOCAL_FUZZ_TRACE") != nullptr) {
      const AppCounters& c = app_->counters();
      std::fprintf(stderr,
                   "state %d, stored %d (write %u), applied %d, poses %u, commands %u, "
                   "nacks %u, storage failures %u\n",
                   static_cast<int>(app_->state()), app_->store().has_active() ? 1 : 0,
                   app_->store().has_active() ? app_->store().active().write_counter : 0u,
                   app_->calibrated() ? 1 : 0, c.poses, c.commands, c.nacks, c.storage_failures);
    }
  }

  /// An operator's command with the next tag; polls once.
  void command(Opcode opcode, std::uint8_t arg0 = 0) {
    protocol::CommandFrame c;
    c.opcode = opcode;
    c.arg[0] = arg0;
    c.tag = ++tag_;
    deliver(protocol::encode(c, kNode));
    poll(1);
  }
  /// The answer the unit gave to the newest command the harness sent through command().
  std::optional<AckCode> last_ack() const { return last_ack_; }

  Application<double>& app() { return *app_; }
  hal::DigitalIoStub& io() { return io_; }
  hal::StorageFake& storage() { return storage_; }
  hal::ClockStub& clock() { return clock_; }
  /// Records the harness saw committed (the store's active record changing to a new one).
  std::uint32_t commits_seen() const { return commits_seen_; }

 private:
  fuzz::ByteReader& in_;
  hal::ClockStub clock_;
  hal::CanLinkSpy can_;
  hal::DigitalIoStub io_;
  hal::StorageFake storage_;
  AppConfig<double> config_ = fuzz_config();
  ForwardModel<double> truth_ = sim::table2_truth();
  decltype(twelve_position_schedule<double>()) schedule_ = twelve_position_schedule<double>();
  std::optional<Application<double>> app_;
  AppCounters counters_{};
  Snapshot last_{};
  std::optional<CalibrationRecord> previous_;  ///< The store's previous record after the last poll.
  bool expected_store_known_ = false;
  Snapshot expected_store_{};
  struct Outstanding {
    std::uint8_t opcode;  ///< kAnyOpcode for a challenge response
    std::uint8_t tag;
    std::uint8_t arg0;  ///< the command's first argument (a start's auto-commit flag)
  };
  std::deque<Outstanding> expected_;
  std::size_t queued_commands_ = 0;
  bool unverified_write_ = false;  ///< since the last boot that read the slots
  bool unverified_erase_ = false;  ///< ...and one was a factory reset's
  /// ...and one was a revert's that took the previous record's counter + 1.
  std::optional<std::uint32_t> unverified_revert_counter_;
  /// ...and one was a revert torn while reads failed: the record it reverted to.
  std::optional<CalibrationRecord> torn_revert_previous_;
  bool self_run_ = false;  ///< a power-up self-calibration runs: it may commit on its own
  bool auto_run_ = false;  ///< an authorised auto-committing start's run: the same
  std::uint32_t solving_polls_ = 0;
  psocal::testing::PulseAccumulator pulses_;  // fractions carried between gates
  std::uint16_t sequence_ = 0;
  std::uint8_t tag_ = 0;
  std::optional<AckCode> last_ack_;
  std::uint32_t commits_seen_ = 0;
};

}  // namespace fuzz_app
}  // namespace psocal::firmware
