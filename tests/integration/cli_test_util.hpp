// Helpers of the end-to-end tests of the `dsp` program: run the built binary (DSP_BINARY) and
// capture its exit status, stdout and stderr; scratch directories for the files it reads and
// writes.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace dsp::test {

inline const std::string kDsp = DSP_BINARY;

struct Output {
  int exit_code = -1;
  std::string out;
  std::string err;
  [[nodiscard]] std::vector<std::string> out_lines() const {
    std::vector<std::string> lines;
    std::istringstream is(out);
    for (std::string line; std::getline(is, line);)
      lines.push_back(line);
    return lines;
  }
};

/// Runs `dsp <args>` through the shell (args are not quoted: test paths have no spaces).
inline Output run(const std::string& args) {
  std::random_device rd;
  const auto err_path =
      std::filesystem::temp_directory_path() /
      ("dsp_cli_test_" + std::to_string(::getpid()) + "_" + std::to_string(rd()) + ".err");
  const std::string cmd = kDsp + " " + args + " 2>" + err_path.string();
  Output r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr)
    return r;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;)
    r.out.append(buf, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream err(err_path);
  r.err.assign(std::istreambuf_iterator<char>(err), std::istreambuf_iterator<char>());
  std::filesystem::remove(err_path);
  return r;
}

inline int count_lines(const std::string& s) {
  int n = 0;
  for (const char c : s)
    n += c == '\n';
  return n;
}

/// A scratch directory removed at the end of the test.
class Scratch {
 public:
  Scratch() {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() /
           ("dsp_cli_" + std::to_string(::getpid()) + "_" + std::to_string(rd()));
    std::filesystem::create_directories(dir_);
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  [[nodiscard]] std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& content) const {
    std::ofstream(dir_ / name, std::ios::binary) << content;
    return path(name);
  }

 private:
  std::filesystem::path dir_;
};

}  // namespace dsp::test
