// Catch2's runner. VRQUAD_TEST_CPU=baseline runs the suite as on a CPU without AVX2 or AVX-512
// (Highway's portable targets only, by its test mock): render() then casts one ray at a time and
// the packet kernel's own tests say they have nothing to test (CTest unit_tests_without_avx2).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <cstdlib>
#include <cstring>
#include <iostream>

#include <hwy/targets.h>

int main(int argc, char* argv[]) {
  if (const char* cpu = std::getenv("VRQUAD_TEST_CPU")) {
    if (std::strcmp(cpu, "baseline") != 0) {
      std::cerr << "VRQUAD_TEST_CPU: expected 'baseline', got '" << cpu << "'\n";
      return 2;
    }
    hwy::SetSupportedTargetsForTest(HWY_EMU128 | HWY_SCALAR);
  }
  return Catch::Session().run(argc, argv);
}
