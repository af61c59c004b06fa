#pragma once
// Image files: OpenEXR (RGBA float32, with string attributes in the header) for the numbers, PNG
// (8-bit RGBA) for a look. Writers go through a temporary file and a rename, so a failure leaves no
// partial output; readers and writers throw std::runtime_error naming the file.
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include <vrquad/raycast/problem/image.hpp>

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

// The formats an external renderer may answer in (external.hpp), named as on the command line:
//   exr    OpenEXR, R G B A as float (or half), as write_exr
//   png16  PNG with 16 bits per channel, RGB or RGBA, value = sample / 65535: values outside [0, 1]
//          are clamped and the resolution is 1.5e-5, so errors below ~1e-5 are not measurable
//   raw    float32 little-endian, R G B A interleaved, row-major, top row first, no header:
//          exactly width * height * 16 bytes
enum class ImageFormat { exr, png16, raw };
ImageFormat parse_image_format(const std::string& name);  // throws std::invalid_argument
const char* to_string(ImageFormat f);
const char* file_extension(ImageFormat f);  // ".exr", ".png", ".raw"

// 16-bit PNG RGBA, each channel clamped to [0, 1]; the reader refuses 8-bit and palette PNGs
// (1/255 steps would hide every error the verification measures) and reads RGB with A = 1.
void write_png16(const std::filesystem::path& file, const Image& image);
Image read_png16(const std::filesystem::path& file);
// raw float32 as above; the reader needs the size (the file has none) and refuses any other length.
void write_raw(const std::filesystem::path& file, const Image& image);
Image read_raw(const std::filesystem::path& file, std::size_t width, std::size_t height);
// Any of the three; width and height are used by raw only.
Image read_image(const std::filesystem::path& file, ImageFormat format, std::size_t width, std::size_t height);

// Writes `bytes` to `file` through write_through_temporary.
void write_file_atomic(const std::filesystem::path& file, const std::string& bytes);

}  // namespace vrquad
