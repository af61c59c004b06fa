#pragma once
// What this CPU does per second on one core, measured, for the bound on a sample's cost that vrquad
// bench prints (studies/README, "The machine's bound"). Each rate is the best of a few timed runs of
// a loop with enough independent chains to fill the pipelines, compiled for every instruction set
// Highway targets and run on the best one this CPU has, as the packet kernel is.
#include <string>

namespace vrquad::studies {

struct MachineRates {
  std::string isa;          // Highway's name of the instruction set measured
  double fma = 0;           // double multiply-adds per second (lanes: a vector of 8 is 8)
  double mixed = 0;         // lane operations per second, multiply-adds and additions in equal numbers
  double division = 0;      // double divisions per second
  double gather = 0;        // doubles gathered per second, random indices into a table in L1
  double stream_bytes = 0;  // bytes per second read from memory (a buffer 4 times the L3 here)
};

// About 0.1 s per rate.
MachineRates measure_machine();

}  // namespace vrquad::studies
