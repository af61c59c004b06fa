#pragma once
// A scratch directory per test case (removed afterwards), so parallel ctest runs do not collide.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace vrquad::testing {

struct Scratch {
  std::filesystem::path dir;
  explicit Scratch(const std::string& prefix = "vrquad_test") {
    static int count = 0;
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    dir = std::filesystem::temp_directory_path() / (prefix + "_" + std::to_string(stamp) + "_" + std::to_string(++count));
    std::filesystem::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  std::filesystem::path operator/(const std::string& name) const { return dir / name; }
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    const auto p = dir / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
};

}  // namespace vrquad::testing
