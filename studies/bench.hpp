#pragma once
#include <filesystem>

namespace vrquad::studies {
// `vrquad bench` (flags in main.cpp).
struct BenchOptions {
  std::filesystem::path out = "results/bench";
  bool quick = false;  // two rows, equal inner and outer rules only
  unsigned threads = 2;  // the two projections at once (2) or one after the other (1)
};
// The study's exit status: 0, or 1 when a vectorized image left packet.hpp's bound.
int run_bench(const BenchOptions& o);
}  // namespace vrquad::studies
