// libFuzzer target: the scene parser (scene_from_json) on arbitrary bytes. Bad input must end in
// std::invalid_argument (what the CLI reports with exit status 2), never in a crash, a sanitizer
// report, another exception type or an allocation the size of the input's numbers. Grids are
// limited to 2^24 samples (128 MB of doubles), well inside run_fuzzer.cmake's 2 GB: the library's
// own limit (12 GB, field.hpp) is for machines, not for a harness.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include <nlohmann/json.hpp>

#include <vrquad/raycast/io/scene_file.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;  // malformed JSON: load_scene reports it before the parser runs
  try {
    const vrquad::Scene scene = vrquad::scene_from_json(j, "/nonexistent-fuzz-dir", /*max_grid_samples=*/double(1 << 24));
    scene.validate();
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
