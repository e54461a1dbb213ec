// Helpers shared by the reader tests: shipped test data, scratch directories and the common
// checks on a reader's failure.
#pragma once

#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <string_view>
#include <system_error>

#include "dsp/io/result.hpp"

namespace dsp::test {

/// The path of a file shipped under tests/data.
inline std::string data(const std::string& name) {
  return std::string(DSP_TEST_DATA_DIR) + "/" + name;
}

/// A fresh, empty directory under the system temp dir, named `prefix` + the running test's name
/// (other characters than letters, digits and '_' replaced by '_') + '_' + a random number,
/// removed with everything in it at destruction.
class TempDir {
 public:
  explicit TempDir(std::string_view prefix) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string test_name = info != nullptr ? std::string(info->name()) : std::string();
    // Parameterised tests are named "Name/0": keep the directory a single path component.
    for (char& c : test_name) {
      if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_') {
        c = '_';
      }
    }
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            (std::string(prefix) + test_name + "_" + std::to_string(rd()));
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  /// The path of `name` inside the directory (the directory itself, with a trailing '/', for "").
  [[nodiscard]] std::string path(const std::string& name) const { return (path_ / name).string(); }

  /// Writes `content` to `name` (creating its parent directories) and returns its path.
  std::string write(const std::string& name, std::string_view content) const {
    std::filesystem::create_directories((path_ / name).parent_path());
    std::ofstream out(path_ / name, std::ios::binary);
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    return path(name);
  }

 private:
  std::filesystem::path path_;
};

/// The reader must fail without throwing, with a one-line message naming the file (and
/// containing `fragment`).
template <class T>
void expect_failure(const dsp::io::Result<T>& r, const std::string& path,
                    const std::string& fragment = "") {
  ASSERT_FALSE(r.ok());
  EXPECT_FALSE(r.error().empty());
  EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
  EXPECT_NE(r.error().find(fragment), std::string::npos) << r.error();
  EXPECT_EQ(r.error().find('\n'), std::string::npos) << "multi-line error: " << r.error();
}

}  // namespace dsp::test
