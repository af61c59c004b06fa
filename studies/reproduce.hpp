#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace vrquad::studies {
// `vrquad reproduce` (flags in main.cpp).
struct ReproduceOptions {
  std::filesystem::path out = "results";
  bool quick = false;             // every study in its --quick form
  std::vector<std::string> skip;  // studies left out
};
// 0 when every study met its expectations, 1 otherwise (one missed an expectation or failed to run).
int run_reproduce(const ReproduceOptions& o);
}  // namespace vrquad::studies
