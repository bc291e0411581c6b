// The Linux board's security edges: key files (length, owner, mode), the credential path,
// the sd_notify datagrams and watchdog interval, and the poll loop's timeouts.
#include "daemon_config.hpp"
#include "loop_policy.hpp"
#include "psocal/hal/doubles/can_link_spy.hpp"
#include "psocal/linux/key_file.hpp"
#include "service_notify.hpp"
#include "temporary_directory.hpp"

#include <gtest/gtest.h>

#include <climits>
#include <cstdlib>
#include <fstream>

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

namespace psocal::linux_board {
namespace {

std::string write_key(const test::TemporaryDirectory& dir, const std::string& text, mode_t mode) {
  const std::string path = (dir.path() / "device.key").string();
  std::ofstream(path, std::ios::trunc) << text;
  ::chmod(path.c_str(), mode);
  return path;
}

const char* const kKey16 = "000102030405060708090a0b0c0d0e0f\n";

TEST(KeyFile, SixteenBytesOwnerOnlyIsRead) {
  test::TemporaryDirectory dir;
  ASSERT_FALSE(dir.path().empty()) << dir.error();
  std::vector<std::uint8_t> key;
  std::string error;
  ASSERT_TRUE(read_key_file(write_key(dir, kKey16, 0600), key, error)) << error;
  ASSERT_EQ(key.size(), 16u);
  EXPECT_EQ(key[15], 0x0f);
  EXPECT_TRUE(read_key_file(write_key(dir, kKey16, 0400), key, error)) << error;
  wipe_key(key);
  EXPECT_TRUE(key.empty());
}

TEST(KeyFile, ShortOddOrNonHexKeysAreRefused) {
  test::TemporaryDirectory dir;
  std::vector<std::uint8_t> key;
  std::string error;
  for (const char* text :
       {"00", "000102030405060708090a0b0c0d0e", "000102030405060708090a0b0c0d0e0f1",
        "000102030405060708090a0b0c0d0e0g", ""}) {
    EXPECT_FALSE(read_key_file(write_key(dir, text, 0600), key, error)) << text;
    EXPECT_NE(error.find("16..64 bytes"), std::string::npos) << error;
  }
  EXPECT_FALSE(read_key_file(write_key(dir, std::string(130, 'a'), 0600), key, error));
}

TEST(KeyFile, GroupOrWorldAccessIsRefused) {
  test::TemporaryDirectory dir;
  std::vector<std::uint8_t> key;
  std::string error;
  for (mode_t mode : {0640, 0604, 0660, 0644, 0602}) {
    EXPECT_FALSE(read_key_file(write_key(dir, kKey16, mode), key, error)) << std::oct << mode;
    EXPECT_NE(error.find("group or others"), std::string::npos) << error;
  }
  EXPECT_FALSE(read_key_file(dir.path().string(), key, error)) << "a directory is not a key file";
  EXPECT_FALSE(read_key_file((dir.path() / "missing").string(), key, error));
}

TEST(KeyFile, AFileOwnedBySomeoneElseIsRefused) {
  // /etc/passwd belongs to root: for any other user it is someone else's; for root, a file
  // made here is chowned away.
  std::vector<std::uint8_t> key;
  std::string error;
  if (::geteuid() != 0) {
    EXPECT_FALSE(read_key_file("/etc/passwd", key, error));
    EXPECT_NE(error.find("owned"), std::string::npos) << error;
    return;
  }
  test::TemporaryDirectory dir;
  const std::string path = write_key(dir, kKey16, 0600);
  ASSERT_EQ(::chown(path.c_str(), 65534, 65534), 0);
  EXPECT_FALSE(read_key_file(path, key, error));
  EXPECT_NE(error.find("owned"), std::string::npos) << error;
}

TEST(KeyFilePath, CredentialsComeFromTheCredentialsDirectory) {
  std::string path, error;
  ASSERT_TRUE(key_file_path("/etc/psocal/device.key", nullptr, path, error));
  EXPECT_EQ(path, "/etc/psocal/device.key");
  ASSERT_TRUE(
      key_file_path("credential:device-key", "/run/credentials/psocald.service", path, error));
  EXPECT_EQ(path, "/run/credentials/psocald.service/device-key");
  EXPECT_FALSE(key_file_path("credential:device-key", nullptr, path, error));
  EXPECT_FALSE(key_file_path("credential:../etc/shadow", "/run/c", path, error));
  EXPECT_FALSE(key_file_path("credential:", "/run/c", path, error));
}

TEST(LoopPolicy, StalledSendsBackOffInsteadOfSpinning) {
  EXPECT_EQ(can_events(0, false), POLLIN);
  EXPECT_EQ(can_events(3, false), POLLIN | POLLOUT);
  EXPECT_EQ(can_events(3, true), POLLIN) << "POLLOUT under ENOBUFS would wake at once";
  EXPECT_EQ(poll_timeout_ms(1000, false, true, 0), kSendRetryMs);
  EXPECT_EQ(poll_timeout_ms(1, false, true, 0), 1);
  EXPECT_EQ(poll_timeout_ms(1000, true, false, 0), 0);
}

// A poll that read frames without finding the link empty may have left more; one that found
// it empty, or read nothing (a unit in fault reads no frames), has not.
TEST(LoopPolicy, TheDrainWatchTellsWhetherAPollLeftFramesWaiting) {
  hal::CanLinkSpy spy;
  DrainWatch link(spy);
  hal::CanFrame frame;
  spy.inbox.resize(3);
  link.start_poll();
  EXPECT_FALSE(link.more_waiting()) << "nothing read yet";
  EXPECT_TRUE(link.receive(frame));
  EXPECT_TRUE(link.receive(frame));
  EXPECT_TRUE(link.more_waiting()) << "a budget of two frames filled, one still waiting";
  link.start_poll();
  EXPECT_TRUE(link.receive(frame));
  EXPECT_FALSE(link.receive(frame));
  EXPECT_FALSE(link.more_waiting()) << "the link came up empty";
  link.start_poll();
  EXPECT_FALSE(link.more_waiting());
  EXPECT_EQ(link.send(frame), hal::CanSend::kSent);
  EXPECT_EQ(spy.sent.size(), 1u) << "sends go straight through";
}

TEST(LoopPolicy, TimeoutsNeverExceedIntNorHalfTheWatchdog) {
  EXPECT_EQ(poll_timeout_ms(0xFFFFFFFFu, false, false, 0), INT_MAX)
      << "cast to int this would be -1: poll would block forever";
  EXPECT_GE(poll_timeout_ms(0xFFFFFFFFu, false, false, 0), 0);
  EXPECT_EQ(poll_timeout_ms(0xFFFFFFFFu, false, false, 10000000u), 5000);
  EXPECT_EQ(poll_timeout_ms(20, false, false, 10000000u), 20);
}

TEST(ServiceNotifier, WatchdogIntervalIsForThisProcessOnly) {
  EXPECT_EQ(watchdog_interval_us("10000000", nullptr, 42), 10000000u);
  EXPECT_EQ(watchdog_interval_us("10000000", "42", 42), 10000000u);
  EXPECT_EQ(watchdog_interval_us("10000000", "43", 42), 0u);
  EXPECT_EQ(watchdog_interval_us(nullptr, nullptr, 42), 0u);
  EXPECT_EQ(watchdog_interval_us("-5", nullptr, 42), 0u);
  EXPECT_EQ(watchdog_interval_us("10s", nullptr, 42), 0u);
}

TEST(ServiceNotifier, SendsDatagramsToTheNotifySocket) {
  test::TemporaryDirectory dir;
  ASSERT_FALSE(dir.path().empty()) << dir.error();
  const std::string path = (dir.path() / "notify").string();
  const int server = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(server, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  ASSERT_LT(path.size(), sizeof address.sun_path);
  std::copy(path.begin(), path.end(), address.sun_path);
  ASSERT_EQ(::bind(server, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "4000000", 1);
  ::unsetenv("WATCHDOG_PID");
  {
    ServiceNotifier notifier;
    EXPECT_TRUE(notifier.enabled());
    EXPECT_EQ(notifier.watchdog_us(), 4000000u);
    EXPECT_TRUE(notifier.send("READY=1"));
    EXPECT_TRUE(notifier.send("WATCHDOG=1"));
  }
  char buffer[64] = {};
  ASSERT_EQ(::recv(server, buffer, sizeof buffer - 1, 0), 7);
  EXPECT_STREQ(buffer, "READY=1");
  char second[64] = {};
  ASSERT_EQ(::recv(server, second, sizeof second - 1, 0), 10);
  EXPECT_STREQ(second, "WATCHDOG=1");
  ::close(server);
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ServiceNotifier none;
  EXPECT_FALSE(none.enabled());
  EXPECT_TRUE(none.send("READY=1")) << "outside systemd there is nothing to tell";
}

}  // namespace
}  // namespace psocal::linux_board
