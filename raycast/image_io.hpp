#pragma once
// Image files: OpenEXR (RGBA float32, with string attributes in the header) for the numbers, PNG
// (8-bit RGBA) for a look. Writers go through a temporary file and a rename, so a failure leaves no
// partial output; readers and writers throw std::runtime_error naming the file.
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "image.hpp"

namespace vrquad {

// Attributes are stored as OpenEXR string attributes under their key (e.g. "vrquad.step").
void write_exr(const std::filesystem::path& file, const Image& image,
               const std::map<std::string, std::string>& attributes = {});

// Reads R, G, B, A (missing channels read as 0, A as 1) and, if asked, the string attributes.
Image read_exr(const std::filesystem::path& file, std::map<std::string, std::string>* attributes = nullptr);

// 8-bit preview: each channel clamped to [0, 1] and scaled by `gain` first (gain > 1 brightens
// error images), alpha written as is.
void write_png(const std::filesystem::path& file, const Image& image, double gain = 1.0);

// The one atomic writer of the project: write(tmp) fills `file`.tmp, which is then renamed to
// `file`; on any failure the temporary is removed and std::runtime_error names `who` and `file`.
void write_through_temporary(const char* who, const std::filesystem::path& file,
                             const std::function<void(const std::filesystem::path& tmp)>& write);

// Writes `bytes` to `file` through write_through_temporary.
void write_file_atomic(const std::filesystem::path& file, const std::string& bytes);

}  // namespace vrquad
