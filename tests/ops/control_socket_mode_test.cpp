// The control socket's mode is set without following a symbolic link. bind(2) is interposed in
// this test binary: right after the real bind, "someone with write access to the directory"
// replaces the new socket file by a symbolic link to a victim file. The old server then ran
// chmod(2) on the path, which followed the link and changed the victim's mode.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <string>

#include "../app/run_command.hpp"
#include "ctracc/app/control_socket_server.hpp"
#include "socket_test_support.hpp"

namespace {
std::atomic<bool> g_replace_after_bind{false};
std::string g_planted_link;  // renamed over the socket file when armed
}  // namespace

// Every bind of this process, the server's included, comes here; the real one is the system
// call.
extern "C" int bind(int fd, const sockaddr* address, socklen_t length) noexcept {
  const int result = static_cast<int>(::syscall(SYS_bind, fd, address, length));
  if (result == 0 && address->sa_family == AF_UNIX && g_replace_after_bind.exchange(false)) {
    const auto* unix_address = reinterpret_cast<const sockaddr_un*>(address);
    std::rename(g_planted_link.c_str(), unix_address->sun_path);
  }
  return result;
}

namespace ctracc::app {
namespace {

class NullHandler : public ControlHandler {
 public:
  nlohmann::json handle(const nlohmann::json&) noexcept override { return {{"ok", true}}; }
};

TEST(ControlSocketMode, ALinkPlantedAfterBindIsNotFollowed) {
  test::TempDirectory dir;
  const std::string victim = dir.file("victim");
  test::write_file(victim, "secret\n");
  ASSERT_EQ(::chmod(victim.c_str(), 0600), 0);
  g_planted_link = dir.file("planted");
  std::filesystem::create_symlink(victim, g_planted_link);

  NullHandler handler;
  ControlSocketServerOptions options;
  options.path = dir.file("ctracc.sock");
  options.mode = 0666;
  ControlSocketServer server(handler, options);
  g_replace_after_bind = true;
  EXPECT_THAT([&] { server.start(); },
              ::testing::ThrowsMessage<ControlSocketError>(::testing::Eq(
                  "control socket " + options.path +
                  ": replaced by a symbolic link right after bind(); not using it (who else "
                  "writes to its directory?)")))
      << "started on a path that is now a symbolic link";
  EXPECT_FALSE(g_replace_after_bind) << "the interposed bind ran";
  EXPECT_EQ(test::file_mode(victim), 0600u) << "the victim's mode was changed through the link";
  EXPECT_EQ(test::read_whole_file(victim), "secret\n");
  EXPECT_FALSE(server.running());
  server.stop();
  EXPECT_TRUE(std::filesystem::is_symlink(options.path)) << "what is not ours is left alone";
}

// The mode comes from bind itself (the umask is set around it) and the process's umask is
// restored.
TEST(ControlSocketMode, TheModeIsSetByBindAndTheUmaskRestored) {
  test::TempDirectory dir;
  NullHandler handler;
  for (const mode_t mode : {mode_t{0660}, mode_t{0600}, mode_t{0666}, mode_t{0700}}) {
    const mode_t old_mask = ::umask(022);
    ControlSocketServerOptions options;
    options.path = dir.file("ctracc.sock");
    options.mode = mode;
    ControlSocketServer server(handler, options);
    server.start();
    EXPECT_EQ(::umask(old_mask), mode_t{022}) << "umask restored";
    EXPECT_EQ(test::file_mode(options.path), mode) << std::oct << mode;
    server.stop();
  }
  ControlSocketServerOptions options;
  options.path = dir.file("ctracc.sock");
  options.mode = 04660;
  ControlSocketServer server(handler, options);
  EXPECT_THAT([&] { server.start(); }, ::testing::ThrowsMessage<ControlSocketError>(::testing::Eq(
                                           "control socket " + options.path +
                                           ": invalid mode: only the permission bits 0777 apply "
                                           "to a socket")));
}

}  // namespace
}  // namespace ctracc::app
