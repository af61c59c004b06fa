// File formats: OpenEXR and PNG images, NRRD volumes, the atomic writer.
#include <catch2/catch.hpp>

#include "../support/scratch.hpp"

#include <vrquad/raycast/io/image_io.hpp>
#include <vrquad/raycast/io/volume_io.hpp>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using Catch::Contains;

namespace {

struct Scratch : vrquad::testing::Scratch {
  Scratch() : vrquad::testing::Scratch("vrquad_test_io") {}
};

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::uint32_t big_endian_u32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(b[at + k]);
  return v;
}

std::int32_t little_endian_i32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t k = 4; k-- > 0;) v = (v << 8) | static_cast<unsigned char>(b[at + k]);
  return static_cast<std::int32_t>(v);
}

// The channel list of an OpenEXR header as (name, pixel type) pairs, read from the bytes so the
// test does not need OpenEXR itself (pixel type 1 = HALF, 2 = FLOAT).
std::vector<std::pair<std::string, int>> exr_channels(const std::string& b) {
  std::size_t at = 8;  // magic number and version
  while (at < b.size() && b[at] != '\0') {
    const std::string name(b.c_str() + at);
    at += name.size() + 1;
    const std::string type(b.c_str() + at);
    at += type.size() + 1;
    const auto size = static_cast<std::size_t>(little_endian_i32(b, at));
    at += 4;
    if (name == "channels" && type == "chlist") {
      std::vector<std::pair<std::string, int>> channels;
      while (b[at] != '\0') {
        const std::string channel(b.c_str() + at);
        at += channel.size() + 1;
        channels.emplace_back(channel, little_endian_i32(b, at));
        at += 16;  // pixel type, pLinear + reserved, x and y sampling
      }
      return channels;
    }
    at += size;
  }
  return {};
}

// A minimal uncompressed OpenEXR file written byte by byte: a 2 x 2 data window at (3, 7) with
// only a FLOAT "G" channel holding 1, 2 (top row) and 3, 4, and a string attribute "note".
std::string hand_made_exr() {
  std::string b;
  const auto i32 = [&](std::int32_t v) {
    for (int k = 0; k < 4; ++k) b += static_cast<char>((static_cast<std::uint32_t>(v) >> (8 * k)) & 0xff);
  };
  const auto f32 = [&](float v) {
    std::int32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    i32(bits);
  };
  const auto attribute = [&](const std::string& name, const std::string& type, std::int32_t size) {
    b += name + '\0' + type + '\0';
    i32(size);
  };
  i32(20000630);
  i32(2);
  attribute("channels", "chlist", 19);
  b += std::string("G\0", 2);
  i32(2);  // FLOAT
  b += std::string(4, '\0');  // pLinear and reserved
  i32(1);
  i32(1);
  b += '\0';
  attribute("compression", "compression", 1);
  b += '\0';
  for (const char* window : {"dataWindow", "displayWindow"}) {
    attribute(window, "box2i", 16);
    for (std::int32_t v : {3, 7, 4, 8}) i32(v);
  }
  attribute("lineOrder", "lineOrder", 1);
  b += '\0';
  attribute("note", "string", 5);
  b += "hello";
  attribute("pixelAspectRatio", "float", 4);
  f32(1);
  attribute("screenWindowCenter", "v2f", 8);
  f32(0);
  f32(0);
  attribute("screenWindowWidth", "float", 4);
  f32(1);
  b += '\0';
  const auto first_line = static_cast<std::int32_t>(b.size() + 16);  // after two 8-byte offsets
  for (std::int32_t offset : {first_line, first_line + 16}) {
    i32(offset);
    i32(0);
  }
  for (std::int32_t y : {7, 8}) {
    i32(y);
    i32(8);
    f32(static_cast<float>(2 * (y - 7) + 1));
    f32(static_cast<float>(2 * (y - 7) + 2));
  }
  return b;
}

vrquad::Image test_image() {
  vrquad::Image image(5, 3);
  for (std::size_t j = 0; j < image.height; ++j)
    for (std::size_t i = 0; i < image.width; ++i)
      for (int c = 0; c < 4; ++c) image.at(i, j, c) = static_cast<double>(10 * j + i) + (c + 1) / 3.0;
  return image;
}

vrquad::Volume test_volume() {
  vrquad::Volume volume;
  volume.size = {3, 4, 5};
  volume.values.resize(3 * 4 * 5);
  for (std::size_t s = 0; s < volume.values.size(); ++s) volume.values[s] = static_cast<double>(s) + 1.0 / 3.0;
  return volume;
}

const std::string kUcharHeader = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n";

}  // namespace

TEST_CASE("EXR round trip is exact to float32 and keeps row order", "[io][exr]") {
  Scratch scratch;
  const auto file = scratch / "image.exr";
  const vrquad::Image image = test_image();
  vrquad::write_exr(file, image);
  const vrquad::Image back = vrquad::read_exr(file);
  REQUIRE(back.width == 5);
  REQUIRE(back.height == 3);
  for (std::size_t j = 0; j < 3; ++j)
    for (std::size_t i = 0; i < 5; ++i)
      for (int c = 0; c < 4; ++c) CHECK(back.at(i, j, c) == static_cast<double>(static_cast<float>(image.at(i, j, c))));
  CHECK(back.at(0, 0, 0) == static_cast<double>(1.0f / 3.0f));
  CHECK(back.at(4, 2, 3) == static_cast<double>(static_cast<float>(24.0 + 4.0 / 3.0)));
  CHECK_FALSE(fs::exists(scratch / "image.exr.tmp"));
}

TEST_CASE("EXR stores four float32 channels RGBA", "[io][exr]") {
  Scratch scratch;
  const auto file = scratch / "image.exr";
  vrquad::write_exr(file, test_image());
  const std::string bytes = slurp(file);
  REQUIRE(bytes.size() > 8);
  CHECK(little_endian_i32(bytes, 0) == 20000630);  // OpenEXR magic number
  const auto channels = exr_channels(bytes);
  REQUIRE(channels.size() == 4);
  std::map<std::string, int> by_name(channels.begin(), channels.end());
  for (const char* name : {"R", "G", "B", "A"}) {
    INFO("channel " << name);
    REQUIRE(by_name.count(name) == 1);
    CHECK(by_name[name] == 2);
  }
}

TEST_CASE("EXR string attributes round trip", "[io][exr]") {
  Scratch scratch;
  const auto file = scratch / "image.exr";
  const std::map<std::string, std::string> attributes = {
      {"vrquad.step", "0.125"}, {"vrquad.rule", "Gauss-Legendre 3 points"}, {"vrquad.empty", ""}};
  vrquad::write_exr(file, test_image(), attributes);
  std::map<std::string, std::string> back = {{"stale", "entry"}};
  vrquad::read_exr(file, &back);
  for (const auto& [key, value] : attributes) {
    INFO("attribute " << key);
    REQUIRE(back.count(key) == 1);
    CHECK(back[key] == value);
  }
  CHECK(back.count("stale") == 0);
}

TEST_CASE("EXR missing channels read as 0 and alpha as 1", "[io][exr]") {
  Scratch scratch;
  const auto file = scratch / "green.exr";
  spit(file, hand_made_exr());
  std::map<std::string, std::string> attributes;
  const vrquad::Image image = vrquad::read_exr(file, &attributes);
  REQUIRE(image.width == 2);
  REQUIRE(image.height == 2);
  for (std::size_t j = 0; j < 2; ++j)
    for (std::size_t i = 0; i < 2; ++i) {
      INFO("pixel " << i << " " << j);
      CHECK(image.at(i, j, 0) == 0.0);
      CHECK(image.at(i, j, 1) == static_cast<double>(2 * j + i + 1));
      CHECK(image.at(i, j, 2) == 0.0);
      CHECK(image.at(i, j, 3) == 1.0);
    }
  CHECK(attributes == std::map<std::string, std::string>{{"note", "hello"}});
}

TEST_CASE("EXR errors name the file", "[io][exr]") {
  Scratch scratch;
  const auto missing = scratch / "missing.exr";
  CHECK_THROWS_AS(vrquad::read_exr(missing), std::runtime_error);
  CHECK_THROWS_WITH(vrquad::read_exr(missing), Contains("missing.exr"));
  const auto garbage = scratch / "garbage.exr";
  spit(garbage, "not an image");
  CHECK_THROWS_WITH(vrquad::read_exr(garbage), Contains("garbage.exr"));
  // "channels" is a predefined attribute of another type, so it cannot hold a string.
  const auto clash = scratch / "clash.exr";
  CHECK_THROWS_AS(vrquad::write_exr(clash, test_image(), {{"channels", "x"}}), std::runtime_error);
  CHECK_FALSE(fs::exists(clash));
  CHECK_FALSE(fs::exists(scratch / "clash.exr.tmp"));
}

TEST_CASE("PNG writes a valid signature and IHDR", "[io][png]") {
  Scratch scratch;
  const auto file = scratch / "preview.png";
  vrquad::Image image = test_image();
  image.at(0, 0, 0) = std::numeric_limits<double>::quiet_NaN();  // must not break the writer
  image.at(1, 0, 1) = -2.0;
  vrquad::write_png(file, image, 4.0);
  const std::string bytes = slurp(file);
  REQUIRE(bytes.size() > 33);
  CHECK(bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
  CHECK(bytes.compare(12, 4, "IHDR") == 0);
  CHECK(big_endian_u32(bytes, 16) == 5);
  CHECK(big_endian_u32(bytes, 20) == 3);
  CHECK(static_cast<int>(bytes[24]) == 8);  // bit depth
  CHECK(static_cast<int>(bytes[25]) == 6);  // colour type RGBA
  CHECK_FALSE(fs::exists(scratch / "preview.png.tmp"));
}

TEST_CASE("Writers into a missing directory throw and leave nothing behind", "[io]") {
  Scratch scratch;
  const auto dir = scratch / "no_such_dir";
  const auto check_clean = [&](const fs::path& file) {
    CHECK_FALSE(fs::exists(file));
    CHECK_FALSE(fs::exists(fs::path(file) += ".tmp"));
    CHECK_FALSE(fs::exists(dir));
  };
  CHECK_THROWS_WITH(vrquad::write_exr(dir / "a.exr", test_image()), Contains("a.exr"));
  check_clean(dir / "a.exr");
  CHECK_THROWS_WITH(vrquad::write_png(dir / "a.png", test_image()), Contains("a.png"));
  check_clean(dir / "a.png");
  CHECK_THROWS_AS(vrquad::write_file_atomic(dir / "a.txt", "text"), std::runtime_error);
  CHECK_THROWS_WITH(vrquad::write_file_atomic(dir / "a.txt", "text"), Contains("a.txt"));
  check_clean(dir / "a.txt");
  CHECK_THROWS_AS(vrquad::write_nrrd(dir / "a.nrrd", test_volume()), std::runtime_error);
  CHECK_THROWS_WITH(vrquad::write_nrrd(dir / "a.nrrd", test_volume()), Contains("a.nrrd"));
  check_clean(dir / "a.nrrd");
}

TEST_CASE("A failed rename removes the temporary", "[io]") {
  // The target is a non-empty directory: the temporary is written, then the rename fails.
  Scratch scratch;
  const auto target = scratch / "occupied";
  fs::create_directories(target / "inside");
  const auto tmp = scratch / "occupied.tmp";
  CHECK_THROWS_AS(vrquad::write_file_atomic(target, "text"), std::runtime_error);
  CHECK_FALSE(fs::exists(tmp));
  CHECK_THROWS_AS(vrquad::write_exr(target, test_image()), std::runtime_error);
  CHECK_FALSE(fs::exists(tmp));
  CHECK_THROWS_AS(vrquad::write_png(target, test_image()), std::runtime_error);
  CHECK_FALSE(fs::exists(tmp));
  CHECK_THROWS_AS(vrquad::write_nrrd(target, test_volume()), std::runtime_error);
  CHECK_FALSE(fs::exists(tmp));
  CHECK(fs::is_directory(target / "inside"));
}

TEST_CASE("write_file_atomic writes and replaces the content", "[io]") {
  Scratch scratch;
  const auto file = scratch / "out.txt";
  vrquad::write_file_atomic(file, "first version, longer");
  vrquad::write_file_atomic(file, std::string("second\0binary", 13));
  CHECK(slurp(file) == std::string("second\0binary", 13));
  CHECK_FALSE(fs::exists(scratch / "out.txt.tmp"));
}

TEST_CASE("NRRD round trip is exact in double with x fastest", "[io][nrrd]") {
  Scratch scratch;
  const auto file = scratch / "volume.nrrd";
  const vrquad::Volume volume = test_volume();
  vrquad::write_nrrd(file, volume);
  CHECK_FALSE(fs::exists(scratch / "volume.nrrd.tmp"));
  const vrquad::Volume back = vrquad::read_nrrd(file);
  CHECK(back.size == volume.size);
  CHECK(back.values == volume.values);

  // The file itself: sizes in x, y, z order and the samples x fastest, after the blank line.
  const std::string bytes = slurp(file);
  CHECK(bytes.find("sizes: 3 4 5\n") != std::string::npos);
  CHECK(bytes.find("type: double\n") != std::string::npos);
  CHECK(bytes.find("encoding: raw\n") != std::string::npos);
  const std::size_t data = bytes.find("\n\n");
  REQUIRE(data != std::string::npos);
  REQUIRE(bytes.size() - (data + 2) == 60 * sizeof(double));
  if (bytes.find("endian: little\n") != std::string::npos) {
    double sample = 0;
    std::memcpy(&sample, bytes.data() + data + 2 + ((3 * 4 + 2) * 3 + 1) * sizeof(double), sizeof sample);
    CHECK(sample == volume.values[(3 * 4 + 2) * 3 + 1]);  // (i, j, k) = (1, 2, 3)
  }
}

TEST_CASE("NRRD with a NaN or Inf sample is rejected with its index", "[io][nrrd]") {
  Scratch scratch;
  const auto file = scratch / "bad.nrrd";
  vrquad::Volume volume = test_volume();
  volume.values[(3 * 4 + 2) * 3 + 1] = std::numeric_limits<double>::quiet_NaN();
  vrquad::write_nrrd(file, volume);
  CHECK_THROWS_AS(vrquad::read_nrrd(file), std::invalid_argument);
  CHECK_THROWS_WITH(vrquad::read_nrrd(file), Contains("index 43") && Contains("bad.nrrd"));
  volume = test_volume();
  volume.values[7] = -std::numeric_limits<double>::infinity();
  vrquad::write_nrrd(file, volume);
  CHECK_THROWS_WITH(vrquad::read_nrrd(file), Contains("index 7"));
}

TEST_CASE("Truncated NRRD data is rejected", "[io][nrrd]") {
  Scratch scratch;
  const auto file = scratch / "cut.nrrd";
  vrquad::write_nrrd(file, test_volume());
  const auto full = fs::file_size(file);
  SECTION("one byte short") { fs::resize_file(file, full - 1); }
  SECTION("one sample short") { fs::resize_file(file, full - sizeof(double)); }
  SECTION("half the data") { fs::resize_file(file, full - 30 * sizeof(double)); }
  CHECK_THROWS_AS(vrquad::read_nrrd(file), std::invalid_argument);
  CHECK_THROWS_WITH(vrquad::read_nrrd(file), Contains("cut.nrrd"));
}

TEST_CASE("An NRRD header line too long for Teem's error buffer is refused before Teem reads it", "[io][nrrd]") {
  // The fuzzer's crash (tests/fuzz/corpus/nrrd/overflow_long_type_line.nrrd): Teem quoted a 1 KB
  // "type:" line in an error formatted into a fixed buffer, and overflowed the stack.
  Scratch scratch;
  const auto file = scratch / "long.nrrd";
  std::ofstream(file, std::ios::binary) << "NRRD0004\ntype: doubl" << std::string(1000, 'f') << "\ndimension: 3\n\n";
  CHECK_THROWS_AS(vrquad::read_nrrd(file), std::invalid_argument);
  CHECK_THROWS_WITH(vrquad::read_nrrd(file), Contains("more than 512"));
}

TEST_CASE("An NRRD claiming more data than its file can hold is refused before allocating", "[io][nrrd]") {
  // The fuzzer's case: 2 x 2 x 2e8 doubles (6.4 GB) claimed by a file of a hundred bytes, under
  // max_grid_samples; Teem would allocate all of it before reading the data.
  Scratch scratch;
  const std::string head = "NRRD0004\ntype: double\ndimension: 3\nsizes: 2 2 200000000\nencoding: ";
  const auto ascii = scratch.write("ascii.nrrd", head + "ascii\n\n0 1 2 3 4 5 6 7\n");
  CHECK_THROWS_WITH(vrquad::read_nrrd(ascii), Contains("ascii.nrrd") && Contains("claims 800000000 double samples") &&
                                                  Contains("refused before allocating"));
  const auto raw = scratch.write("raw.nrrd", head + "raw\nendian: little\n\n" + std::string(64, '\0'));
  CHECK_THROWS_WITH(vrquad::read_nrrd(raw), Contains("refused before allocating"));
  const auto gz = scratch.write("gz.nrrd", head + "gzip\nendian: little\n\n" + std::string(64, '\0'));
  CHECK_THROWS_WITH(vrquad::read_nrrd(gz), Contains("refused before allocating"));
}

TEST_CASE("NRRD headers other than 3-D scalar are rejected", "[io][nrrd]") {
  Scratch scratch;
  const auto file = scratch / "odd.nrrd";
  SECTION("dimension 2") {
    spit(file, "NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: raw\n\n" + std::string(4, '\1'));
    CHECK_THROWS_AS(vrquad::read_nrrd(file), std::invalid_argument);
    CHECK_THROWS_WITH(vrquad::read_nrrd(file), Contains("dimension 2") && Contains("odd.nrrd"));
  }
  SECTION("zero size") {
    spit(file, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 0 2\nencoding: raw\n\n");
    CHECK_THROWS_AS(vrquad::read_nrrd(file), std::invalid_argument);
  }
  SECTION("vector axis") {
    spit(file, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 3 2 2\nkinds: 3-vector domain domain\n"
               "encoding: raw\n\n" + std::string(12, '\1'));
    CHECK_THROWS_AS(vrquad::read_nrrd(file), std::invalid_argument);
  }
  SECTION("not a NRRD") {
    spit(file, "hello\n");
    CHECK_THROWS_AS(vrquad::read_nrrd(file), std::invalid_argument);
  }
  SECTION("sizes too large to allocate, refused from the header") {
    // 8e15 samples: Teem would try to allocate 64 PB for the data of this 100-byte file.
    spit(file, "NRRD0004\ntype: double\ndimension: 3\nsizes: 200000 200000 200000\nendian: little\nencoding: raw\n\n" +
                   std::string(16, '\1'));
    CHECK_THROWS_WITH(vrquad::read_nrrd(file), Contains("refused") && Contains("odd.nrrd"));
  }
}

TEST_CASE("Missing NRRD file is rejected with its name", "[io][nrrd]") {
  Scratch scratch;
  const auto file = scratch / "absent.nrrd";
  CHECK_THROWS_AS(vrquad::read_nrrd(file), std::runtime_error);
  CHECK_THROWS_WITH(vrquad::read_nrrd(file), Contains("absent.nrrd"));
}

TEST_CASE("8-bit NRRD converts to double", "[io][nrrd]") {
  Scratch scratch;
  const auto file = scratch / "bytes.nrrd";
  const std::string samples = {'\0', '\1', '\2', '\3', '\x7f', '\x80', '\xfe', '\xff'};
  spit(file, kUcharHeader + samples);
  const vrquad::Volume volume = vrquad::read_nrrd(file);
  CHECK(volume.size == std::array<std::size_t, 3>{2, 2, 2});
  CHECK(volume.values == std::vector<double>{0, 1, 2, 3, 127, 128, 254, 255});
}

TEST_CASE("write_nrrd rejects a malformed volume", "[io][nrrd]") {
  Scratch scratch;
  vrquad::Volume volume = test_volume();
  volume.values.pop_back();
  CHECK_THROWS_AS(vrquad::write_nrrd(scratch / "v.nrrd", volume), std::invalid_argument);
  CHECK_FALSE(fs::exists(scratch / "v.nrrd"));
}

TEST_CASE("16-bit PNG round trip is exact to half a step of 1/65535 and clamps to [0, 1]", "[io][png16]") {
  Scratch dir;
  vrquad::Image im(5, 3);
  for (std::size_t n = 0; n < im.data.size(); ++n) im.data[n] = double(n) / double(im.data.size() - 1);
  im.data[1] = -0.5, im.data[2] = 1.5;
  vrquad::write_png16(dir / "a.png", im);
  const vrquad::Image back = vrquad::read_png16(dir / "a.png");
  REQUIRE(back.width == 5);
  REQUIRE(back.height == 3);
  for (std::size_t n = 0; n < im.data.size(); ++n)
    CHECK(std::abs(back.data[n] - std::clamp(im.data[n], 0.0, 1.0)) <= 0.5 / 65535 + 1e-15);
}

TEST_CASE("The 16-bit PNG reader refuses 8-bit PNGs and garbage, naming the file", "[io][png16]") {
  Scratch dir;
  vrquad::write_png(dir / "eight.png", vrquad::Image(4, 4));
  CHECK_THROWS_WITH(vrquad::read_png16(dir / "eight.png"), Contains("eight.png") && Contains("not a 16-bit"));
  spit(dir / "junk.png", "not a png at all");
  CHECK_THROWS_WITH(vrquad::read_png16(dir / "junk.png"), Contains("junk.png"));
  CHECK_THROWS_WITH(vrquad::read_png16(dir / "missing.png"), Contains("missing.png"));
}

TEST_CASE("raw float32 round trip is exact to float, little-endian, top row first", "[io][raw]") {
  Scratch dir;
  vrquad::Image im(3, 2);
  for (std::size_t n = 0; n < im.data.size(); ++n) im.data[n] = 0.1 * double(n) - 0.7;
  im.at(1, 0, 2) = 1.0;   // top row, second pixel, B: float 1 is 00 00 80 3f little-endian
  im.at(0, 1, 0) = -2.0;  // second row, first pixel, R: float -2 is 00 00 00 c0
  vrquad::write_raw(dir / "a.raw", im);
  const std::string bytes = slurp(dir / "a.raw");
  REQUIRE(bytes.size() == 3 * 2 * 16);
  CHECK(bytes.substr((0 * 3 + 1) * 16 + 2 * 4, 4) == std::string("\x00\x00\x80\x3f", 4));
  CHECK(bytes.substr((1 * 3 + 0) * 16 + 0 * 4, 4) == std::string("\x00\x00\x00\xc0", 4));
  const vrquad::Image back = vrquad::read_raw(dir / "a.raw", 3, 2);
  for (std::size_t n = 0; n < im.data.size(); ++n) CHECK(back.data[n] == static_cast<float>(im.data[n]));
  CHECK_THROWS_WITH(vrquad::read_raw(dir / "a.raw", 2, 3 + 1), Contains("96 bytes, expected 2 x 4 RGBA float32 = 128"));
  CHECK(vrquad::read_image(dir / "a.raw", vrquad::ImageFormat::raw, 3, 2).data == back.data);
  CHECK(vrquad::parse_image_format("png16") == vrquad::ImageFormat::png16);
  CHECK_THROWS_AS(vrquad::parse_image_format("tiff"), std::invalid_argument);
}
