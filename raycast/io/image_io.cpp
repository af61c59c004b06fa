#include "image_io.hpp"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <png.h>

#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <climits>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <vector>

namespace vrquad {
namespace {

namespace fs = std::filesystem;
constexpr const char* kChannels[4] = {"R", "G", "B", "A"};

std::runtime_error file_error(const char* who, const fs::path& file, const std::string& reason) {
  return std::runtime_error(std::string("vrquad::") + who + ": '" + file.string() + "': " + reason);
}

void check_image(const char* who, const fs::path& file, const Image& image) {
  if (image.width == 0 || image.height == 0 || image.data.size() != image.width * image.height * 4)
    throw file_error(who, file, "malformed image (" + std::to_string(image.width) + " x " +
                                    std::to_string(image.height) + ", " + std::to_string(image.data.size()) +
                                    " values)");
}

}  // namespace

// Readers of `file` never see a half-written file: either the rename happens or nothing changes.
void write_through_temporary(const char* who, const fs::path& file, const std::function<void(const fs::path&)>& write) {
  fs::path tmp = file;
  tmp += ".tmp";
  try {
    write(tmp);
    fs::rename(tmp, file);
  } catch (const std::exception& e) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw file_error(who, file, e.what());
  }
}

namespace {

// libpng reports errors by longjmp, which must not cross a frame with live C++ objects; so the
// message is copied into a plain buffer and png_encode keeps only trivially destructible locals.
struct PngErrors {
  char message[256] = "unknown libpng error";
};

void png_fail(png_structp png, png_const_charp message) {
  auto* errors = static_cast<PngErrors*>(png_get_error_ptr(png));
  std::snprintf(errors->message, sizeof errors->message, "%s", message);
  png_longjmp(png, 1);
}

void png_ignore_warning(png_structp, png_const_charp) {}

const char* png_encode(std::FILE* out, png_uint_32 width, png_uint_32 height, int bit_depth, png_bytepp rows,
                       PngErrors* errors) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, errors, png_fail, png_ignore_warning);
  if (!png) return "libpng: cannot create write struct";
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return "libpng: cannot create info struct";
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return errors->message;
  }
  png_init_io(png, out);
  png_set_IHDR(png, info, width, height, bit_depth, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (bit_depth == 16 && std::endian::native == std::endian::little) png_set_swap(png);  // PNG is big-endian
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return nullptr;
}

// Reads a 16-bit RGB or RGBA PNG into malloc'ed RGBA samples (*pixels, host order; the caller
// frees them), under the same longjmp rule as png_encode.
// Both buffers are reached through pointers to the caller's variables, never through locals
// assigned after setjmp (whose values are indeterminate after the longjmp).
const char* png_decode(std::FILE* in, png_uint_32* width, png_uint_32* height, png_uint_16** pixels,
                       png_bytepp* row_pointers, PngErrors* errors) {
  *pixels = nullptr;
  *row_pointers = nullptr;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, errors, png_fail, png_ignore_warning);
  if (!png) return "libpng: cannot create read struct";
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return "libpng: cannot create info struct";
  }
  if (setjmp(png_jmpbuf(png))) {
    std::free(*row_pointers);
    std::free(*pixels);
    *row_pointers = nullptr;
    *pixels = nullptr;
    png_destroy_read_struct(&png, &info, nullptr);
    return errors->message;
  }
  png_init_io(png, in);
  png_read_info(png, info);
  *width = png_get_image_width(png, info);
  *height = png_get_image_height(png, info);
  const int depth = png_get_bit_depth(png, info), type = png_get_color_type(png, info);
  if (depth != 16 || (type != PNG_COLOR_TYPE_RGB && type != PNG_COLOR_TYPE_RGBA)) {
    std::snprintf(errors->message, sizeof errors->message,
                  "not a 16-bit RGB or RGBA PNG (bit depth %d, colour type %d): 8-bit steps of 1/255 hide the "
                  "errors being measured", depth, type);
    png_longjmp(png, 1);
  }
  if (type == PNG_COLOR_TYPE_RGB) png_set_add_alpha(png, 0xffff, PNG_FILLER_AFTER);
  if (std::endian::native == std::endian::little) png_set_swap(png);
  png_read_update_info(png, info);
  if (*width == 0 || *height == 0 || double(*width) * double(*height) > double(1u << 28)) {
    std::snprintf(errors->message, sizeof errors->message, "image size %u x %u out of range", *width, *height);
    png_longjmp(png, 1);
  }
  *pixels = static_cast<png_uint_16*>(std::malloc(std::size_t(*width) * *height * 4 * sizeof(png_uint_16)));
  *row_pointers = static_cast<png_bytepp>(std::malloc(*height * sizeof(png_bytep)));
  if (!*pixels || !*row_pointers) {
    std::snprintf(errors->message, sizeof errors->message, "out of memory");
    png_longjmp(png, 1);
  }
  for (png_uint_32 j = 0; j < *height; ++j)
    (*row_pointers)[j] = reinterpret_cast<png_bytep>(*pixels + std::size_t(j) * *width * 4);
  png_read_image(png, *row_pointers);
  png_read_end(png, nullptr);
  std::free(*row_pointers);
  *row_pointers = nullptr;
  png_destroy_read_struct(&png, &info, nullptr);
  return nullptr;
}

// Opens `file`, runs the libpng coder on it and turns its failure into an exception.
template <class Code>
void with_png_file(const fs::path& file, const char* mode, Code code) {
  std::FILE* f = std::fopen(file.c_str(), mode);
  if (!f) throw std::runtime_error(std::string("cannot open: ") + std::strerror(errno));
  PngErrors errors;
  const char* failure = code(f, &errors);
  const bool close_failed = std::fclose(f) != 0;
  if (failure) throw std::runtime_error(failure);
  if (close_failed) throw std::runtime_error(std::string("cannot finish: ") + std::strerror(errno));
}

png_byte to_byte(double v) {
  if (!(v > 0.0)) return 0;  // also maps NaN to 0
  if (v >= 1.0) return 255;
  return static_cast<png_byte>(v * 255.0 + 0.5);
}

}  // namespace

void write_exr(const fs::path& file, const Image& image, const std::map<std::string, std::string>& attributes) {
  check_image("write_exr", file, image);
  if (image.width > INT_MAX || image.height > INT_MAX) throw file_error("write_exr", file, "image too large");
  const std::vector<float> pixels(image.data.begin(), image.data.end());
  write_through_temporary("write_exr", file, [&](const fs::path& tmp) {
    Imf::Header header(static_cast<int>(image.width), static_cast<int>(image.height));
    header.compression() = Imf::ZIP_COMPRESSION;  // lossless: the files carry numbers, not looks
    Imf::FrameBuffer frame;
    for (int c = 0; c < 4; ++c) {
      header.channels().insert(kChannels[c], Imf::Channel(Imf::FLOAT));
      frame.insert(kChannels[c], Imf::Slice::Make(Imf::FLOAT, pixels.data() + c, header.dataWindow(),
                                                  4 * sizeof(float), 4 * sizeof(float) * image.width));
    }
    // A key that names a predefined attribute of another type ("channels", ...) throws here.
    for (const auto& [key, value] : attributes) header.insert(key, Imf::StringAttribute(value));
    Imf::OutputFile out(tmp.c_str(), header);  // closed at the end of the scope, before the rename
    out.setFrameBuffer(frame);
    out.writePixels(static_cast<int>(image.height));
  });
}

Image read_exr(const fs::path& file, std::map<std::string, std::string>* attributes) {
  try {
    Imf::InputFile in(file.c_str());
    const Imath::Box2i window = in.header().dataWindow();
    const auto width = static_cast<std::size_t>(window.max.x - window.min.x + 1);
    const auto height = static_cast<std::size_t>(window.max.y - window.min.y + 1);
    std::vector<float> pixels(width * height * 4);
    Imf::FrameBuffer frame;
    for (int c = 0; c < 4; ++c)
      frame.insert(kChannels[c], Imf::Slice::Make(Imf::FLOAT, pixels.data() + c, window, 4 * sizeof(float),
                                                  4 * sizeof(float) * width, 1, 1, c == 3 ? 1.0 : 0.0));
    in.setFrameBuffer(frame);
    in.readPixels(window.min.y, window.max.y);
    Image image(width, height);
    image.data.assign(pixels.begin(), pixels.end());
    if (attributes) {
      std::map<std::string, std::string> found;
      for (auto it = in.header().begin(); it != in.header().end(); ++it)
        if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) found[it.name()] = s->value();
      *attributes = std::move(found);
    }
    return image;
  } catch (const std::exception& e) {
    throw file_error("read_exr", file, e.what());
  }
}

void write_png(const fs::path& file, const Image& image, double gain) {
  check_image("write_png", file, image);
  if (image.width > PNG_UINT_31_MAX || image.height > PNG_UINT_31_MAX)
    throw file_error("write_png", file, "image too large");
  std::vector<png_byte> bytes(image.data.size());
  for (std::size_t n = 0; n < bytes.size(); ++n)
    bytes[n] = to_byte(n % 4 == 3 ? image.data[n] : gain * image.data[n]);
  std::vector<png_bytep> rows(image.height);
  for (std::size_t j = 0; j < image.height; ++j) rows[j] = bytes.data() + j * image.width * 4;
  write_through_temporary("write_png", file, [&](const fs::path& tmp) {
    with_png_file(tmp, "wb", [&](std::FILE* f, PngErrors* errors) {
      return png_encode(f, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
                        rows.data(), errors);
    });
  });
}

void write_png16(const fs::path& file, const Image& image) {
  check_image("write_png16", file, image);
  if (image.width > PNG_UINT_31_MAX || image.height > PNG_UINT_31_MAX)
    throw file_error("write_png16", file, "image too large");
  std::vector<png_uint_16> samples(image.data.size());
  for (std::size_t n = 0; n < samples.size(); ++n) {
    const double v = image.data[n];
    samples[n] = !(v > 0.0) ? 0 : v >= 1.0 ? 65535 : static_cast<png_uint_16>(v * 65535.0 + 0.5);
  }
  std::vector<png_bytep> rows(image.height);
  for (std::size_t j = 0; j < image.height; ++j) rows[j] = reinterpret_cast<png_bytep>(samples.data() + j * image.width * 4);
  write_through_temporary("write_png16", file, [&](const fs::path& tmp) {
    with_png_file(tmp, "wb", [&](std::FILE* f, PngErrors* errors) {
      return png_encode(f, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 16,
                        rows.data(), errors);
    });
  });
}

Image read_png16(const fs::path& file) {
  try {
    png_uint_32 width = 0, height = 0;
    png_uint_16* pixels = nullptr;
    png_bytepp rows = nullptr;
    // Owned from here on, whatever throws (a failed fclose, the Image allocation).
    std::unique_ptr<png_uint_16, decltype(&std::free)> owner(nullptr, &std::free);
    with_png_file(file, "rb", [&](std::FILE* f, PngErrors* errors) {
      const char* failure = png_decode(f, &width, &height, &pixels, &rows, errors);
      owner.reset(pixels);
      return failure;
    });
    Image image(width, height);
    for (std::size_t n = 0; n < image.data.size(); ++n) image.data[n] = pixels[n] / 65535.0;
    return image;
  } catch (const std::exception& e) {
    throw file_error("read_png16", file, e.what());
  }
}

void write_raw(const fs::path& file, const Image& image) {
  check_image("write_raw", file, image);
  std::string bytes(image.data.size() * 4, '\0');
  for (std::size_t n = 0; n < image.data.size(); ++n) {
    auto bits = std::bit_cast<std::uint32_t>(static_cast<float>(image.data[n]));
    if constexpr (std::endian::native == std::endian::big) bits = __builtin_bswap32(bits);
    std::memcpy(bytes.data() + 4 * n, &bits, 4);
  }
  write_file_atomic(file, bytes);
}

Image read_raw(const fs::path& file, std::size_t width, std::size_t height) {
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec) throw file_error("read_raw", file, ec.message());
  const std::size_t expected = width * height * 16;
  if (size != expected)
    throw file_error("read_raw", file, std::to_string(size) + " bytes, expected " + std::to_string(width) + " x " +
                                           std::to_string(height) + " RGBA float32 = " + std::to_string(expected));
  std::ifstream in(file, std::ios::binary);
  std::string bytes(expected, '\0');
  if (!in.read(bytes.data(), static_cast<std::streamsize>(expected))) throw file_error("read_raw", file, "read failed");
  Image image(width, height);
  for (std::size_t n = 0; n < image.data.size(); ++n) {
    std::uint32_t bits;
    std::memcpy(&bits, bytes.data() + 4 * n, 4);
    if constexpr (std::endian::native == std::endian::big) bits = __builtin_bswap32(bits);
    image.data[n] = std::bit_cast<float>(bits);
  }
  return image;
}

ImageFormat parse_image_format(const std::string& name) {
  if (name == "exr") return ImageFormat::exr;
  if (name == "png16") return ImageFormat::png16;
  if (name == "raw") return ImageFormat::raw;
  throw std::invalid_argument("image format: expected exr, png16 or raw, got '" + name + "'");
}
const char* to_string(ImageFormat f) { return f == ImageFormat::exr ? "exr" : f == ImageFormat::png16 ? "png16" : "raw"; }
const char* file_extension(ImageFormat f) { return f == ImageFormat::exr ? ".exr" : f == ImageFormat::png16 ? ".png" : ".raw"; }

Image read_image(const fs::path& file, ImageFormat format, std::size_t width, std::size_t height) {
  switch (format) {
    case ImageFormat::exr: return read_exr(file);
    case ImageFormat::png16: return read_png16(file);
    case ImageFormat::raw: return read_raw(file, width, height);
  }
  throw std::invalid_argument("read_image: unknown format");
}

void write_file_atomic(const fs::path& file, const std::string& bytes) {
  write_through_temporary("write_file_atomic", file, [&](const fs::path& tmp) {
    errno = 0;
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(std::string("cannot open for writing: ") + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw std::runtime_error("write failed");
  });
}

}  // namespace vrquad
