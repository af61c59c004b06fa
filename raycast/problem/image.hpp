#pragma once
// An RGBA image in double precision, as the casters produce it.
//
// Conventions (used by every camera, file writer and study):
//   * pixel (i, j): column i = 0 .. width-1 from left to right, row j = 0 .. height-1 from top to
//     bottom, the order of every image file format;
//   * channels R, G, B, A in that order; colour is not premultiplied by anything beyond what the
//     VRI itself does (I of eq. (1) is already the composited colour), A = 1 - T(D);
//   * storage is row-major, 4 doubles per pixel. The verification reads these doubles; files are a
//     float32 copy (OpenEXR) and an 8-bit preview (PNG).
#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace vrquad {

// One pixel: R, G, B, A.
using Rgba = std::array<double, 4>;

struct Image {
  std::size_t width = 0, height = 0;
  std::vector<double> data;  // (j * width + i) * 4 + channel

  Image() = default;
  Image(std::size_t w, std::size_t h) : width(w), height(h) {
    if (w == 0 || h == 0)
      throw std::invalid_argument("vrquad::Image: width and height must be >= 1, got " +
                                  std::to_string(w) + " x " + std::to_string(h));
    data.assign(w * h * 4, 0.0);
  }
  double& at(std::size_t i, std::size_t j, int channel) { return data[(j * width + i) * 4 + channel]; }
  double at(std::size_t i, std::size_t j, int channel) const { return data[(j * width + i) * 4 + channel]; }
};

}  // namespace vrquad
