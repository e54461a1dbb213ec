// Replays the fuzz targets' inputs in the normal build: every file under
// tests/fuzz/regressions/<target>/ (inputs that once crashed, leaked or hung a fuzz target, kept
// by scripts/fuzz.sh) and tests/fuzz/seeds/<target>/ goes through the same parse entry point and
// the same contract checks as in the fuzz target (tests/fuzz/fuzz_targets.hpp): the entry point
// returns, no exception escapes, and an error is one line naming the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/fuzz_targets.hpp"

namespace {

namespace fs = std::filesystem;

const fs::path kFuzzDir = DSP_FUZZ_DIR;

/// The regular files directly in `dir`, sorted; none when it does not exist.
std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return files;
  }
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) {
      files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs `target` on every file of `dir`; returns how many there were.
std::size_t replay(const dsp::fuzz::Target& target, const fs::path& dir) {
  const std::vector<fs::path> files = files_in(dir);
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    std::string violation;
    EXPECT_NO_THROW(violation = target.run(read_bytes(file)));
    EXPECT_EQ(violation, "");
  }
  return files.size();
}

class FuzzInputs : public ::testing::TestWithParam<dsp::fuzz::Target> {};

TEST_P(FuzzInputs, SeedsKeepTheContract) {
  const dsp::fuzz::Target& target = GetParam();
  // Every target has hand-written seeds, so this test never passes vacuously.
  EXPECT_GT(replay(target, kFuzzDir / "seeds" / std::string(target.name)), 0u)
      << "no seeds for " << target.name;
}

TEST_P(FuzzInputs, RegressionsKeepTheContract) {
  const dsp::fuzz::Target& target = GetParam();
  // Often none: a target without findings has no directory.
  replay(target, kFuzzDir / "regressions" / std::string(target.name));
}

TEST(FuzzRegressions, EveryDirectoryBelongsToATarget) {
  std::error_code ec;
  if (!fs::is_directory(kFuzzDir / "regressions", ec)) {
    return;
  }
  for (const fs::directory_entry& e : fs::directory_iterator(kFuzzDir / "regressions")) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(std::any_of(std::begin(dsp::fuzz::kTargets), std::end(dsp::fuzz::kTargets),
                            [&](const dsp::fuzz::Target& t) { return t.name == name; }))
        << name << " under tests/fuzz/regressions is not a fuzz target";
  }
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzInputs, ::testing::ValuesIn(dsp::fuzz::kTargets),
                         [](const ::testing::TestParamInfo<dsp::fuzz::Target>& p) {
                           return std::string(p.param.name);
                         });

}  // namespace
