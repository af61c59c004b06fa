// libFuzzer target: the scene parser (scene_from_json) on arbitrary bytes. Bad input must end in
// std::invalid_argument (what the CLI reports with exit status 2), never in a crash, a sanitizer
// report, another exception type or an allocation the size of the input's numbers.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include <nlohmann/json.hpp>

#include <vrquad/raycast/scene.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;  // malformed JSON: load_scene reports it before the parser runs
  try {
    const vrquad::Scene scene = vrquad::scene_from_json(j, "/nonexistent-fuzz-dir");
    scene.validate();
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
