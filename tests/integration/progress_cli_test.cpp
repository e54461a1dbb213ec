// The progress line of long runs: on stderr when it is a terminal (a pseudo-terminal here),
// nothing when it is not.
#include <gtest/gtest.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>

#include "integration/cli_test_util.hpp"

namespace {

const std::string kData = DSP_TEST_DATA_DIR;
const std::string kExamples = DSP_EXAMPLES_DIR;
const std::string kLak = kData + "/movingai/2d/lak303d.map";

/// Runs `dsp args` with stderr on a pseudo-terminal and stdout on /dev/null; returns what the
/// terminal received.
std::string run_on_terminal(const std::string& args) {
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  if (pid == 0) {
    const std::string cmd = dsp::test::kDsp + " " + args + " >/dev/null";
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::string seen;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n <= 0)
      break;  // EIO once the child has closed the terminal
    seen.append(buf, static_cast<std::size_t>(n));
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(master);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << seen;
  return seen;
}

TEST(Progress, NothingWhenStderrIsNotATerminal) {
  const dsp::test::Output r =
      dsp::test::run("plan --map " + kLak + " --scen " + kLak + ".scen --every 4 --output json");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_TRUE(r.err.empty()) << r.err;
  const dsp::test::Output s = dsp::test::run("simulate --truth " + kExamples +
                                             "/tunnel/truth.map --start 10,4 --goal 50,4");
  ASSERT_EQ(s.exit_code, 0);
  EXPECT_TRUE(s.err.empty()) << s.err;
}

TEST(Progress, ALineOnATerminal) {
  const std::string plan =
      run_on_terminal("plan --map " + kLak + " --scen " + kLak + ".scen --every 4 --output json");
  EXPECT_NE(plan.find("dsp: 1 / "), std::string::npos) << plan;
  EXPECT_NE(plan.find(" queries, "), std::string::npos) << plan;
  EXPECT_NE(plan.find(" elapsed"), std::string::npos) << plan;
  EXPECT_NE(plan.find("left"), std::string::npos) << "the expected remaining time: " << plan;
  // Redrawn in place and erased at the end.
  EXPECT_EQ(plan.find('\n'), std::string::npos) << plan;
  EXPECT_NE(plan.rfind("\r\033[K"), std::string::npos);
  const std::string sim = run_on_terminal("simulate --truth " + kExamples +
                                          "/tunnel/truth.map --start 10,4 --goal 50,4");
  EXPECT_NE(sim.find(" steps, "), std::string::npos) << sim;
  const std::string staged = run_on_terminal("plan --map " + kData +
                                             "/octomap/geb079.bt --start 355,34,11 --goal 60,100,8 "
                                             "--updates " +
                                             kData + "/octomap/geb079_replan.updates");
  EXPECT_NE(staged.find(" plans, "), std::string::npos) << staged;
}

}  // namespace
