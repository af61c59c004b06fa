#pragma once
#include <filesystem>

namespace vrquad::studies {
// `vrquad bench` (flags in main.cpp).
struct BenchOptions {
  std::filesystem::path out = "results/bench";
  bool quick = false;  // two rows, equal inner and outer rules only
};
// The study's exit status: 0, or 1 when a vectorized image left packet.hpp's bound.
int run_bench(const BenchOptions& o);
}  // namespace vrquad::studies
