// The two-slot record store: any slot contents, then any sequence of store, revert, erase and
// reboot with write failures, torn writes and read failures injected. Invariants:
// - a record load() activates is finite everywhere, with positive diagonal and sigmas >= 0;
// - any record store() accepts, load() after a reboot returns exactly (the round trip);
// - after a clean reboot the active record is the last one the store reported written (a
//   failed write, a read glitch before it or a torn write loses nothing and rolls nothing
//   back), or, after a failed revert or erase, one of the records it may have left.
#include "fuzz_support.hpp"

#include "psocal/firmware/calibration_store.hpp"
#include "psocal/hal/doubles/storage_fake.hpp"

#include <cmath>
#include <optional>

namespace psocal::firmware {
namespace {

using Bytes = std::uint8_t[kRecordSize];

bool same(const CalibrationRecord& a, const CalibrationRecord& b) {
  Bytes x, y;
  serialise(a, x);
  serialise(b, y);
  return std::memcmp(x, y, kRecordSize) == 0;
}

void check_loaded(const CalibrationRecord& r) {
  bool finite = std::isfinite(r.residual_rms_ug) && std::isfinite(r.condition) &&
                r.residual_rms_ug >= 0 && r.condition >= 0;
  for (int i = 0; i < 6; ++i) finite = finite && std::isfinite(r.Ka[i]) && r.sigma_Ka[i] >= 0;
  for (int i = 0; i < 3; ++i) finite = finite && std::isfinite(r.Da[i]) && r.sigma_Da[i] >= 0;
  if (!finite) {
    std::fprintf(stderr,
                 "record: residual %g condition %g sigma_Ka %g %g %g %g %g %g sigma_Da %g %g %g\n",
                 static_cast<double>(r.residual_rms_ug), static_cast<double>(r.condition),
                 static_cast<double>(r.sigma_Ka[0]), static_cast<double>(r.sigma_Ka[1]),
                 static_cast<double>(r.sigma_Ka[2]), static_cast<double>(r.sigma_Ka[3]),
                 static_cast<double>(r.sigma_Ka[4]), static_cast<double>(r.sigma_Ka[5]),
                 static_cast<double>(r.sigma_Da[0]), static_cast<double>(r.sigma_Da[1]),
                 static_cast<double>(r.sigma_Da[2]));
  }
  PSOCAL_FUZZ_CHECK(finite, "load() activated a record with a non-finite or negative field");
  bool diagonal = true;
  for (int a = 0; a < 3; ++a) diagonal = diagonal && r.Ka[ka_index(a, a)] > 0;
  PSOCAL_FUZZ_CHECK(diagonal, "load() activated a record with a non-positive diagonal");
}

CalibrationRecord record_from(fuzz::ByteReader& in) {
  CalibrationRecord r;
  const std::uint8_t raw = in.u8();
  // Mostly plausible records (so the round trip is reached), sometimes raw bit patterns.
  for (int i = 0; i < 6; ++i) {
    const bool diagonal = i == 0 || i == 3 || i == 5;
    r.Ka[i] =
        (raw & 1) ? in.f64() : (diagonal ? 5.6e5 : 0.0) + static_cast<double>(in.u16()) - 32768.0;
    r.sigma_Ka[i] = (raw & 2) ? in.f32() : static_cast<float>(in.u8());
  }
  for (int i = 0; i < 3; ++i) {
    r.Da[i] = (raw & 1) ? in.f64() : static_cast<double>(in.u16()) - 32768.0;
    r.sigma_Da[i] = (raw & 2) ? in.f32() : static_cast<float>(in.u8());
  }
  r.residual_rms_ug = (raw & 4) ? in.f32() : static_cast<float>(in.u8());
  r.condition = (raw & 4) ? in.f32() : static_cast<float>(in.u8());
  r.verdict = in.u8();
  r.poses = in.u8();
  return r;
}

/// Arms the fake's fault knobs for the next write from one byte: none, a write that fails
/// untouched, or one torn after `at` bytes. (A read-back failure after a complete write is
/// left out: the store cannot know the write landed.)
void arm_write_faults(hal::StorageFake& storage, std::uint8_t mode, std::uint8_t at) {
  storage.fail_writes = mode % 3 == 1;
  storage.tear_at = mode % 3 == 2 ? static_cast<int>(at % kRecordSize) : -1;
}
void disarm(hal::StorageFake& storage) {
  storage.fail_writes = false;
  storage.tear_at = -1;
  storage.fail_reads = false;
}

struct Expectation {
  bool known = false;  // false until the first successful operation tells us what is stored
  std::optional<CalibrationRecord> first;   // the record a clean reboot must find (or none)
  std::optional<CalibrationRecord> second;  // an alternative it may find instead
  bool allows(const CalibrationStore& store) const {
    const auto is = [&](const std::optional<CalibrationRecord>& want) {
      return want ? store.has_active() && same(store.active(), *want) : !store.has_active();
    };
    return is(first) || (second.has_value() && is(second));
  }
};

}  // namespace
}  // namespace psocal::firmware

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace psocal;
  using namespace psocal::firmware;
  fuzz::ByteReader in(data, size);
  hal::StorageFake storage;
  // Any slot contents: erased, a valid record, or raw bytes (CRC fixed up or not).
  for (auto& slot : storage.slots) {
    const std::uint8_t how = in.u8();
    if ((how & 3) == 1) {
      CalibrationRecord r = record_from(in);
      r.write_counter = in.u32();
      Bytes b;
      serialise(r, b);
      std::memcpy(slot.data(), b, kRecordSize);
    } else if ((how & 3) >= 2) {
      in.bytes(slot.data(), kRecordSize);
      if ((how & 3) == 3) {  // a CRC that matches: reach the field checks behind it
        const std::uint32_t crc = crc32(slot.data(), kRecordSize - 4);
        for (int i = 0; i < 4; ++i)
          slot[kRecordSize - 4 + static_cast<std::size_t>(i)] =
              static_cast<std::uint8_t>(crc >> (8 * i));
      }
    }
  }
  std::optional<CalibrationStore> store;
  store.emplace(storage);
  Expectation expect;
  if (store->load() == Status::kOk) {
    if (store->has_active()) check_loaded(store->active());
    if (store->has_previous()) check_loaded(store->previous());
    expect.known = true;
    if (store->has_active()) expect.first = store->active();
  }
  for (int op = 0; op < 24 && !in.empty(); ++op) {
    const std::uint8_t code = in.u8();
    const std::uint8_t mode = in.u8();
    const std::uint8_t at = in.u8();
    if (std::getenv("PSOCAL_FUZZ_TRACE") != nullptr) {
      std::fprintf(stderr,
                   "op %d mode %d at %d; before: active %d (write %u) previous %d known %d\n",
                   code % 4, mode, at, store->has_active() ? 1 : 0,
                   store->has_active() ? store->active().write_counter : 0u,
                   store->has_previous() ? 1 : 0, store->known() ? 1 : 0);
    }
    switch (code % 4) {
      case 0: {  // store
        const CalibrationRecord record = record_from(in);
        arm_write_faults(storage, mode, at);
        const Status status = store->store(record);
        disarm(storage);
        if (status == Status::kOk) {
          PSOCAL_FUZZ_CHECK(store->has_active(), "store() ok but nothing active");
          CalibrationRecord written = record;
          written.write_counter = store->active().write_counter;
          PSOCAL_FUZZ_CHECK(same(store->active(), written), "store() ok but another record active");
          // The round trip: what store() accepted, a reboot loads exactly.
          CalibrationStore rebooted(storage);
          PSOCAL_FUZZ_CHECK(rebooted.load() == Status::kOk, "load() failed after store() ok");
          PSOCAL_FUZZ_CHECK(rebooted.has_active() && same(rebooted.active(), written),
                            "a record store() accepted did not load back after a reboot");
          expect.known = true;
          expect.first = written;
          expect.second.reset();
        }  // a failed store() leaves the expectation as it was: nothing lost
        break;
      }
      case 1: {  // revert
        // A store that could not read the medium re-reads it first (revert() does the same).
        if (!store->known()) (void)store->load();
        const bool had_previous = store->has_previous();
        const std::optional<CalibrationRecord> active =
            store->has_active() ? std::optional<CalibrationRecord>(store->active()) : std::nullopt;
        const std::optional<CalibrationRecord> previous =
            had_previous ? std::optional<CalibrationRecord>(store->previous()) : std::nullopt;
        arm_write_faults(storage, mode, at);
        const Status status = store->revert();
        disarm(storage);
        if (status == Status::kOk) {
          PSOCAL_FUZZ_CHECK(had_previous, "revert() ok without a previous record");
          expect.known = true;
          expect.first = store->active();
          expect.second.reset();
        } else if (had_previous && expect.known) {
          // A torn revert may leave the old active or (its slot now corrupt) the previous one
          // with its old counter.
          expect.first = active;
          expect.second = previous;
        }
        break;
      }
      case 2: {  // erase
        if (!store->known()) (void)store->load();
        const bool knew = store->known();
        const std::optional<CalibrationRecord> active =
            store->has_active() ? std::optional<CalibrationRecord>(store->active()) : std::nullopt;
        arm_write_faults(storage, mode, at);
        const int writes = storage.writes;
        const Status status = store->erase();
        disarm(storage);
        PSOCAL_FUZZ_CHECK(status != Status::kOk || !store->has_active(), "erase() ok, yet active");
        if (!knew && !store->known()) {
          // The slots could not be read: the erase must refuse before writing (its order
          // protects the active record only when the store knows which slot that is).
          PSOCAL_FUZZ_CHECK(status == Status::kStorageFailed && storage.writes == writes,
                            "erase() wrote while the slots were unknown");
          break;  // nothing written: the expectation stands
        }
        expect.known = expect.known || status == Status::kOk;
        if (status == Status::kOk) {
          expect.first.reset();
          expect.second.reset();
        } else if (expect.known) {
          expect.second.reset();  // a failed erase may have erased everything, or nothing
          if (active) {
            expect.second = active;
            expect.first.reset();
          }
        }
        break;
      }
      case 3: {  // power cycle, the boot's reads possibly failing
        store.emplace(storage);
        storage.fail_reads = (mode & 1) != 0;
        const Status status = store->load();
        disarm(storage);
        if (status == Status::kOk) {
          if (store->has_active()) check_loaded(store->active());
          if (expect.known) {
            PSOCAL_FUZZ_CHECK(expect.allows(*store),
                              "after a reboot the active record is not the last one written "
                              "(lost or rolled back)");
          }
        }
        break;
      }
    }
  }
  // The end of the run is a power cycle too.
  CalibrationStore last(storage);
  if (last.load() == Status::kOk) {
    if (last.has_active()) check_loaded(last.active());
    if (expect.known) {
      PSOCAL_FUZZ_CHECK(expect.allows(last),
                        "after the last reboot the active record is not the "
                        "last one written (lost or rolled back)");
    }
  }
  return 0;
}
