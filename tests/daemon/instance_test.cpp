// One headboothd per state directory: the real binary started while another process holds the
// state directory's lock refuses at once, naming that process's pid, and leaves the control
// socket path alone.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "headbooth/booth/pid_lock.h"
#include "headbooth_test/paths.h"

namespace {

namespace fs = std::filesystem;

TEST(DaemonInstance, ASecondDaemonOnTheSameStateDirectoryRefusesNamingTheFirst) {
    const fs::path daemon = headbooth::test::binaryDir() / "bin" / "headboothd";
    if (::access(daemon.c_str(), X_OK) != 0) GTEST_SKIP() << "no " << daemon;
    const fs::path dir =
        fs::temp_directory_path() / ("headbooth-instance-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir / "state");
    const fs::path socket = dir / "control.sock";
    std::ofstream(dir / "headbooth.toml")
        << "[storage]\nstate_dir = \"" << (dir / "state").string() << "\"\n[booth]\n"
        << "control_socket = \"" << socket.string() << "\"\n";
    std::ofstream(socket) << "not a socket";  // must stay as it is
    // This test plays the first daemon.
    auto first = headbooth::booth::PidLock::acquire(dir / "state" / "headboothd.lock");
    ASSERT_TRUE(first.ok()) << first.error().message;

    const std::string cmd = "timeout 60 '" + daemon.string() + "' --config '" +
                            (dir / "headbooth.toml").string() + "' 2>&1";
    FILE* p = ::popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    std::string out;
    char buf[1024];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    const int st = ::pclose(p);
    EXPECT_EQ(WIFEXITED(st) ? WEXITSTATUS(st) : -1, 1) << out;
    EXPECT_NE(out.find("Busy: " + (dir / "state" / "headboothd.lock").string() +
                       " is held by pid " + std::to_string(::getpid()) +
                       ": another headboothd runs with the state directory"),
              std::string::npos)
        << out;
    std::ifstream in(socket);
    std::string kept;
    std::getline(in, kept);
    EXPECT_EQ(kept, "not a socket");
    if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
