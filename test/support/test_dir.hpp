// A fresh, empty directory per test: named by the suite's prefix, the
// process and the running test, so parallel ctest processes and the tests
// of one binary never share one.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace boomsense::testing {

inline std::filesystem::path fresh_test_dir(const std::string& prefix) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() /
      (prefix + std::to_string(::getpid()) + "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace boomsense::testing
