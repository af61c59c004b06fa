// libFuzzer target: the NRRD reader (read_nrrd, through Teem) on arbitrary files. Bad headers and
// data must end in std::invalid_argument, never in a crash, a sanitizer report or a huge allocation.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <vrquad/raycast/io/volume_io.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string file = "/tmp/vrquad-fuzz-" + std::to_string(::getpid()) + ".nrrd";
  std::FILE* f = std::fopen(file.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    (void)vrquad::read_nrrd(file);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
