#pragma once
// Per-test scratch folders and small file readers shared by the test programs.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace railsan::test {

// A fresh folder named after the running test and this process, removed when it goes out of scope.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& prefix) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            (prefix + "_" + info->test_suite_name() + "_" + info->name() + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline std::vector<std::string> split_lines(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// CSV fields (no quoting: railsan's CSV files never quote); a trailing comma yields an empty field.
inline std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream in(line);
  for (std::string field; std::getline(in, field, ',');) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

// The largest move a robot made between two of its rows in steps.csv (Chebyshev distance).
inline int longest_move(const std::string& steps_csv, const std::string& agent) {
  int longest = 0;
  std::map<std::string, std::pair<int, int>> last;  // episode -> previous (row, col)
  for (const auto& line : split_lines(steps_csv)) {
    const auto f = split_csv(line);
    if (f.size() < 6 || f[2] != agent) continue;
    const std::pair<int, int> at{std::stoi(f[4]), std::stoi(f[5])};
    if (last.count(f[0])) {
      longest = std::max({longest, std::abs(at.first - last[f[0]].first), std::abs(at.second - last[f[0]].second)});
    }
    last[f[0]] = at;
  }
  return longest;
}

}  // namespace railsan::test
