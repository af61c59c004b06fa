#include "image_io.hpp"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <png.h>

#include <cerrno>
#include <climits>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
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

const char* png_encode(std::FILE* out, png_uint_32 width, png_uint_32 height, png_bytepp rows,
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
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return nullptr;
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
    std::FILE* out = std::fopen(tmp.c_str(), "wb");
    if (!out) throw std::runtime_error(std::string("cannot open for writing: ") + std::strerror(errno));
    PngErrors errors;
    const char* failure = png_encode(out, static_cast<png_uint_32>(image.width),
                                     static_cast<png_uint_32>(image.height), rows.data(), &errors);
    const bool close_failed = std::fclose(out) != 0;
    if (failure) throw std::runtime_error(failure);
    if (close_failed) throw std::runtime_error(std::string("cannot finish writing: ") + std::strerror(errno));
  });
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
