#pragma once
// Scalar volumes as NRRD files (Teem's nrrd library, the format of the paper's datasets).
//
// A volume is nx * ny * nz samples, x fastest (index (k * ny + j) * nx + i), values as double.
// Reading accepts 3-D NRRDs of any scalar type (converted to double); it rejects, with a message
// naming the file: missing or unreadable files, headers whose sizes disagree with the data,
// dimensions other than 3, non-scalar data, and NaN or Inf samples (with the index of the first).
// Before anything is allocated: headers claiming more than max_samples (default max_grid_samples,
// field.hpp), or more data than the file can hold (raw or hex: its bytes; text: a byte per sample;
// gzip or bzip2: 1/1100 of its bytes, above deflate's largest ratio, so a bzip2 file of a nearly
// constant volume can be refused), and detached data named by a format string.
#include <array>
#include <cstddef>
#include <filesystem>
#include <vector>

#include <vrquad/raycast/problem/field.hpp>

namespace vrquad {

struct Volume {
  std::array<std::size_t, 3> size{0, 0, 0};  // nx, ny, nz
  std::vector<double> values;
};

// Throws std::invalid_argument for bad data or headers, std::runtime_error for I/O failures.
Volume read_nrrd(const std::filesystem::path& file, double max_samples = max_grid_samples);

// Writes a double-precision NRRD (raw encoding; detached data not used), atomically.
void write_nrrd(const std::filesystem::path& file, const Volume& volume);

}  // namespace vrquad
