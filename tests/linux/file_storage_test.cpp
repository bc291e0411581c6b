// FileStorage on a real, fresh directory: round trips, slot independence, erased and odd-sized
// slot files, the temp file a crash leaves behind, unusable directories and bad arguments.
#include "psocal/hal/linux/file_storage.hpp"

#include "temporary_directory.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include <linux/capability.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace psocal::hal {

// gtest prints an enum class as raw bytes; the name is what a failure should show.
void PrintTo(Result result, std::ostream* os) { *os << to_string(result); }

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

constexpr std::uint8_t kErased = 0xFF;

// Bytes that differ from their neighbours, from erased bytes and between slots (by `seed`).
Bytes record_bytes(std::size_t length, std::uint8_t seed) {
  Bytes bytes(length);
  for (std::size_t i = 0; i < length; ++i) {
    bytes[i] = static_cast<std::uint8_t>((seed + 7 * i) % 251);
  }
  return bytes;
}

Bytes erased_bytes(std::size_t length) { return Bytes(length, kErased); }

Bytes first_bytes(const Bytes& bytes, std::size_t count) {
  return Bytes(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(count));
}

Bytes concatenated(Bytes head, const Bytes& tail) {
  head.insert(head.end(), tail.begin(), tail.end());
  return head;
}

struct ReadBack {
  Result result;
  Bytes bytes;
};

ReadBack read_slot(Storage& storage, std::size_t slot, std::size_t length) {
  // Zero-filled, so that erased bytes in the answer must have come from read() itself.
  ReadBack back{Result::kOk, Bytes(length, 0x00)};
  back.result = storage.read(slot, back.bytes.data(), length);
  return back;
}

// Writes a file behind FileStorage's back, as a crash or another program would.
void write_raw_file(const fs::path& path, const Bytes& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << "cannot write " << path;
}

Bytes raw_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::size_t entries_in(const fs::path& directory) {
  return static_cast<std::size_t>(
      std::distance(fs::directory_iterator(directory), fs::directory_iterator()));
}

class FileStorageTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_FALSE(directory_.path().empty()) << directory_.error(); }

  const fs::path& directory() const { return directory_.path(); }
  fs::path slot_file(std::size_t slot) const {
    return directory() / ("slot" + std::to_string(slot) + ".bin");
  }
  fs::path temp_file(std::size_t slot) const {
    return directory() / ("slot" + std::to_string(slot) + ".bin.tmp");
  }

 private:
  test::TemporaryDirectory directory_;
};

TEST_F(FileStorageTest, SlotFilesAreNamedAsDocumented) {
  FileStorage storage(directory().string());
  EXPECT_EQ(storage.slot_path(0), slot_file(0).string());
  EXPECT_EQ(storage.slot_path(1), slot_file(1).string());
  EXPECT_EQ(storage.slot_size(), FileStorage::kDefaultSlotSize);
}

// The thermal model's area lives beside the records in the same directory: its own files,
// its own slot size, and writing one area leaves the other's files as they were.
TEST_F(FileStorageTest, ANamedAreaBesideTheRecordsKeepsItsOwnFiles) {
  FileStorage records(directory().string());
  FileStorage model(directory().string(), FileStorage::kThermalSlotSize, "thermal");
  EXPECT_EQ(model.slot_path(1), (directory() / "thermal1.bin").string());
  EXPECT_EQ(model.slot_size(), FileStorage::kThermalSlotSize);
  const Bytes record = record_bytes(records.slot_size(), 4);
  const Bytes big = record_bytes(1236, 9);
  ASSERT_EQ(records.write(1, record.data(), record.size()), Result::kOk);
  const Bytes record_file = raw_file(slot_file(1));
  ASSERT_EQ(model.write(1, big.data(), big.size()), Result::kOk);
  EXPECT_EQ(read_slot(model, 1, big.size()).bytes, big);
  EXPECT_EQ(raw_file(slot_file(1)), record_file);
  EXPECT_EQ(read_slot(records, 1, record.size()).bytes, record);
}

TEST_F(FileStorageTest, EachSlotReadsBackWhatWasWrittenToIt) {
  FileStorage storage(directory().string());
  for (std::size_t slot = 0; slot < kStorageSlots; ++slot) {
    SCOPED_TRACE("slot " + std::to_string(slot));
    const Bytes record = record_bytes(storage.slot_size(), static_cast<std::uint8_t>(slot + 1));
    ASSERT_EQ(storage.write(slot, record.data(), record.size()), Result::kOk);
    const ReadBack back = read_slot(storage, slot, record.size());
    EXPECT_EQ(back.result, Result::kOk);
    EXPECT_EQ(back.bytes, record);
  }
}

TEST_F(FileStorageTest, ARecordSurvivesANewFileStorageOnTheSameDirectory) {
  const Bytes record = record_bytes(100, 3);
  {
    FileStorage writer(directory().string());
    ASSERT_EQ(writer.write(1, record.data(), record.size()), Result::kOk);
  }
  FileStorage reader(directory().string());
  const ReadBack back = read_slot(reader, 1, record.size());
  EXPECT_EQ(back.result, Result::kOk);
  EXPECT_EQ(back.bytes, record);
}

TEST_F(FileStorageTest, AShortWriteFillsTheRestOfTheSlotFileWithErasedBytes) {
  FileStorage storage(directory().string());
  const Bytes record = record_bytes(10, 5);
  ASSERT_EQ(storage.write(0, record.data(), record.size()), Result::kOk);

  const Bytes whole_slot = concatenated(record, erased_bytes(storage.slot_size() - 10));
  EXPECT_EQ(raw_file(slot_file(0)), whole_slot);
  EXPECT_EQ(read_slot(storage, 0, storage.slot_size()).bytes, whole_slot);
}

TEST_F(FileStorageTest, AShorterWriteReplacesTheWholeEarlierRecord) {
  FileStorage storage(directory().string());
  const Bytes long_record = record_bytes(64, 11);
  const Bytes short_record = record_bytes(8, 99);
  ASSERT_EQ(storage.write(0, long_record.data(), long_record.size()), Result::kOk);
  ASSERT_EQ(storage.write(0, short_record.data(), short_record.size()), Result::kOk);

  // Nothing of the long record may remain past the short one.
  EXPECT_EQ(read_slot(storage, 0, 64).bytes, concatenated(short_record, erased_bytes(56)));
}

TEST_F(FileStorageTest, WritingOneSlotLeavesTheOtherSlotAndItsFileUntouched) {
  FileStorage storage(directory().string());
  const Bytes first = record_bytes(storage.slot_size(), 1);
  const Bytes second = record_bytes(storage.slot_size(), 2);
  const Bytes first_again = record_bytes(storage.slot_size(), 3);
  ASSERT_EQ(storage.write(0, first.data(), first.size()), Result::kOk);
  ASSERT_EQ(storage.write(1, second.data(), second.size()), Result::kOk);
  const Bytes second_file_before = raw_file(slot_file(1));

  ASSERT_EQ(storage.write(0, first_again.data(), first_again.size()), Result::kOk);

  EXPECT_EQ(read_slot(storage, 0, first_again.size()).bytes, first_again);
  EXPECT_EQ(read_slot(storage, 1, second.size()).bytes, second);
  EXPECT_EQ(raw_file(slot_file(1)), second_file_before);
}

TEST_F(FileStorageTest, ANeverWrittenSlotReadsAsErased) {
  FileStorage storage(directory().string());
  const Bytes record = record_bytes(storage.slot_size(), 4);
  ASSERT_EQ(storage.write(0, record.data(), record.size()), Result::kOk);

  const ReadBack back = read_slot(storage, 1, storage.slot_size());
  EXPECT_EQ(back.result, Result::kOk);
  EXPECT_EQ(back.bytes, erased_bytes(storage.slot_size()));
  EXPECT_FALSE(fs::exists(slot_file(1))) << "a read must not create the slot file";
}

TEST_F(FileStorageTest, AnEmptySlotFileReadsAsErased) {
  write_raw_file(slot_file(0), {});
  FileStorage storage(directory().string());
  const ReadBack back = read_slot(storage, 0, storage.slot_size());
  EXPECT_EQ(back.result, Result::kOk);
  EXPECT_EQ(back.bytes, erased_bytes(storage.slot_size()));
}

TEST_F(FileStorageTest, ATruncatedSlotFileReadsAsErasedPastItsEnd) {
  FileStorage storage(directory().string());
  const Bytes record = record_bytes(storage.slot_size(), 6);
  ASSERT_EQ(storage.write(0, record.data(), record.size()), Result::kOk);
  fs::resize_file(slot_file(0), 100);

  const ReadBack back = read_slot(storage, 0, storage.slot_size());
  EXPECT_EQ(back.result, Result::kOk);
  EXPECT_EQ(back.bytes,
            concatenated(first_bytes(record, 100), erased_bytes(storage.slot_size() - 100)));
}

TEST_F(FileStorageTest, AnOversizedSlotFileReadsAsItsFirstSlotSizeBytes) {
  FileStorage storage(directory().string());
  const Bytes oversized = record_bytes(storage.slot_size() + 44, 8);
  write_raw_file(slot_file(1), oversized);

  const ReadBack back = read_slot(storage, 1, storage.slot_size());
  EXPECT_EQ(back.result, Result::kOk);
  EXPECT_EQ(back.bytes, first_bytes(oversized, storage.slot_size()));

  // The next write replaces the whole file, so the excess does not come back.
  const Bytes record = record_bytes(20, 9);
  ASSERT_EQ(storage.write(1, record.data(), record.size()), Result::kOk);
  EXPECT_EQ(fs::file_size(slot_file(1)), storage.slot_size());
}

TEST_F(FileStorageTest, AStaleTempFileFromAnInterruptedWriteDoesNotShadowTheSlot) {
  FileStorage storage(directory().string());
  const Bytes good = record_bytes(storage.slot_size(), 12);
  ASSERT_EQ(storage.write(0, good.data(), good.size()), Result::kOk);
  // A crash between writing the temp file and renaming it leaves both files; slot 1's temp
  // file stands for a crash during the very first write of that slot.
  write_raw_file(temp_file(0), record_bytes(storage.slot_size() + 10, 200));
  write_raw_file(temp_file(1), record_bytes(storage.slot_size() / 2, 201));
  const Bytes good_file_before = raw_file(slot_file(0));

  FileStorage after_restart(directory().string());
  EXPECT_EQ(read_slot(after_restart, 0, good.size()).bytes, good);
  const ReadBack never_renamed = read_slot(after_restart, 1, good.size());
  EXPECT_EQ(never_renamed.result, Result::kOk);
  EXPECT_EQ(never_renamed.bytes, erased_bytes(good.size()));
  EXPECT_EQ(raw_file(slot_file(0)), good_file_before);
}

TEST_F(FileStorageTest, TheWriteAfterAnInterruptedOneReplacesTheStaleTempFile) {
  FileStorage storage(directory().string());
  const Bytes good = record_bytes(storage.slot_size(), 13);
  ASSERT_EQ(storage.write(0, good.data(), good.size()), Result::kOk);
  // Longer than a slot, so that a temp file reused without truncation would show its tail.
  write_raw_file(temp_file(0), record_bytes(storage.slot_size() + 10, 202));

  const Bytes next = record_bytes(30, 14);
  ASSERT_EQ(storage.write(0, next.data(), next.size()), Result::kOk);

  EXPECT_EQ(raw_file(slot_file(0)), concatenated(next, erased_bytes(storage.slot_size() - 30)));
  EXPECT_FALSE(fs::exists(temp_file(0)));
}

TEST_F(FileStorageTest, AMissingDirectoryIsAnIoErrorForReadAndWrite) {
  const fs::path missing = directory() / "never-created";
  FileStorage storage(missing.string());
  const Bytes record = record_bytes(16, 15);

  // Not "erased": a unit whose storage is gone must not look like one never calibrated.
  EXPECT_EQ(read_slot(storage, 0, 16).result, Result::kIoError);
  EXPECT_EQ(storage.write(0, record.data(), record.size()), Result::kIoError);
  EXPECT_FALSE(fs::exists(missing)) << "the directory must exist; FileStorage does not make it";
}

TEST_F(FileStorageTest, ADirectoryPathNamingARegularFileIsAnIoError) {
  const fs::path not_a_directory = directory() / "plain-file";
  write_raw_file(not_a_directory, record_bytes(4, 16));
  FileStorage storage(not_a_directory.string());
  const Bytes record = record_bytes(16, 17);

  EXPECT_EQ(read_slot(storage, 0, 16).result, Result::kIoError);
  EXPECT_EQ(storage.write(0, record.data(), record.size()), Result::kIoError);
  EXPECT_EQ(raw_file(not_a_directory), record_bytes(4, 16));
}

// What the read-only check found (root runs it on a thread without capabilities).
enum ReadOnlyOutcome : int {
  kReadOnlyHeld = 0,
  kSlot0Written = 1,
  kSlot1Written = 2,
  kRecordLost = 3,
  kCannotDropPrivileges = 10,
};

int check_read_only_directory(const std::string& directory, const Bytes& good, const Bytes& next) {
  FileStorage storage(directory);
  if (storage.write(0, next.data(), next.size()) != Result::kIoError) return kSlot0Written;
  if (storage.write(1, next.data(), next.size()) != Result::kIoError) return kSlot1Written;
  const ReadBack back = read_slot(storage, 0, good.size());
  if (back.result != Result::kOk || back.bytes != good) return kRecordLost;
  return kReadOnlyHeld;
}

TEST_F(FileStorageTest, AReadOnlyDirectoryFailsWritesAndKeepsTheStoredRecord) {
  FileStorage storage(directory().string());
  const Bytes good = record_bytes(storage.slot_size(), 18);
  ASSERT_EQ(storage.write(0, good.data(), good.size()), Result::kOk);
  const Bytes next = record_bytes(storage.slot_size(), 19);
  fs::permissions(directory(), fs::perms::owner_read | fs::perms::owner_exec);
  if (::geteuid() != 0) {
    EXPECT_EQ(check_read_only_directory(directory().string(), good, next), kReadOnlyHeld);
    return;
  }
  // Permission bits do not stop root, whose capabilities override them: the check runs on a
  // thread that has dropped every capability, as a confined daemon would run. A raw capset
  // changes the calling thread only (and needs no libcap), so the rest of the test process
  // keeps its rights.
  int outcome = kCannotDropPrivileges;
  std::thread confined([&] {
    __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
    __user_cap_data_struct none[_LINUX_CAPABILITY_U32S_3] = {};
    if (::syscall(SYS_capset, &header, none) != 0) return;
    outcome = check_read_only_directory(directory().string(), good, next);
  });
  confined.join();
  if (outcome == kCannotDropPrivileges) GTEST_SKIP() << "cannot drop capabilities here";
  EXPECT_EQ(outcome, kReadOnlyHeld);
}

TEST_F(FileStorageTest, UnwritableTempFileFailsTheWriteAndKeepsTheStoredRecord) {
  FileStorage storage(directory().string());
  const Bytes good = record_bytes(storage.slot_size(), 20);
  ASSERT_EQ(storage.write(0, good.data(), good.size()), Result::kOk);
  // A directory where the temp file goes cannot be opened for writing, whoever runs the test.
  fs::create_directory(temp_file(0));

  const Bytes next = record_bytes(storage.slot_size(), 21);
  EXPECT_EQ(storage.write(0, next.data(), next.size()), Result::kIoError);
  EXPECT_EQ(read_slot(storage, 0, good.size()).bytes, good);
}

TEST_F(FileStorageTest, ASlotPathTakenByADirectoryFailsBothWaysAndLeavesNoTempFile) {
  fs::create_directory(slot_file(1));
  FileStorage storage(directory().string());
  const Bytes record = record_bytes(16, 22);

  EXPECT_EQ(read_slot(storage, 1, 16).result, Result::kIoError);
  // The rename over a directory fails; the temp file must not be left behind.
  EXPECT_EQ(storage.write(1, record.data(), record.size()), Result::kIoError);
  EXPECT_FALSE(fs::exists(temp_file(1)));
}

TEST_F(FileStorageTest, ASlotIndexPastTheLastIsAnInvalidArgument) {
  FileStorage storage(directory().string());
  const Bytes record = record_bytes(16, 23);
  const std::size_t bad_slots[] = {kStorageSlots, kStorageSlots + 1,
                                   std::numeric_limits<std::size_t>::max()};
  for (std::size_t slot : bad_slots) {
    SCOPED_TRACE("slot " + std::to_string(slot));
    EXPECT_EQ(read_slot(storage, slot, 16).result, Result::kInvalidArgument);
    EXPECT_EQ(storage.write(slot, record.data(), record.size()), Result::kInvalidArgument);
  }
  EXPECT_EQ(entries_in(directory()), 0u) << "a rejected write must not create any file";
}

TEST_F(FileStorageTest, ALengthPastTheSlotSizeIsAnInvalidArgument) {
  constexpr std::size_t kSmallSlot = 32;
  FileStorage storage(directory().string(), kSmallSlot);
  EXPECT_EQ(storage.slot_size(), kSmallSlot);
  const Bytes exact = record_bytes(kSmallSlot, 24);
  const Bytes too_long = record_bytes(kSmallSlot + 1, 25);

  EXPECT_EQ(storage.write(0, exact.data(), exact.size()), Result::kOk);
  EXPECT_EQ(storage.write(0, too_long.data(), too_long.size()), Result::kInvalidArgument);
  EXPECT_EQ(read_slot(storage, 0, kSmallSlot + 1).result, Result::kInvalidArgument);
  // The rejected write changed nothing.
  EXPECT_EQ(read_slot(storage, 0, kSmallSlot).bytes, exact);
}

}  // namespace
}  // namespace psocal::hal
