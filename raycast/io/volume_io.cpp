#include "volume_io.hpp"

#include <vrquad/raycast/problem/field.hpp>
#include "image_io.hpp"

#include <teem/nrrd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>

#include <vrquad/quadrature/text.hpp>

namespace vrquad {
namespace {

namespace fs = std::filesystem;

// A wrapped Nrrd points at memory it does not own, so it must be nixed, not nuked.
class NrrdGuard {
 public:
  explicit NrrdGuard(bool owns_data = true) : nrrd_(nrrdNew()), owns_data_(owns_data) {
    if (!nrrd_) throw std::bad_alloc();
  }
  ~NrrdGuard() { owns_data_ ? nrrdNuke(nrrd_) : nrrdNix(nrrd_); }
  NrrdGuard(const NrrdGuard&) = delete;
  NrrdGuard& operator=(const NrrdGuard&) = delete;
  Nrrd* get() const { return nrrd_; }

 private:
  Nrrd* nrrd_;
  bool owns_data_;
};

// Teem accumulates a chain of messages in a global biff buffer, outermost first; the last line
// says what actually went wrong. Taking the messages also clears the buffer for the next call.
std::string teem_error() {
  char* raw = biffGetDone(NRRD);
  std::string chain = raw ? raw : "";
  std::free(raw);
  while (!chain.empty() && (chain.back() == '\n' || chain.back() == ' ')) chain.pop_back();
  std::string line = chain.substr(chain.find_last_of('\n') + 1);  // npos + 1 == 0
  if (const auto tag = line.find("] "); line.starts_with('[') && tag != std::string::npos)
    if (const auto colon = line.find(": ", tag); colon != std::string::npos) line.erase(0, colon + 2);
  return line.empty() ? "unknown Teem error" : line;
}

std::string where(const char* who, const fs::path& file) {
  return std::string("vrquad::") + who + ": '" + file.string() + "': ";
}

}  // namespace

Volume read_nrrd(const fs::path& file, double max_samples) {
  const auto io_error = [&](const std::string& why) { return std::runtime_error(where("read_nrrd", file) + why); };
  const auto bad = [&](const std::string& why) { return std::invalid_argument(where("read_nrrd", file) + why); };
  std::error_code ec;
  if (!fs::exists(file, ec)) throw io_error("no such file");
  if (!fs::is_regular_file(file, ec)) throw io_error("not a regular file");
  errno = 0;
  std::ifstream header(file, std::ios::binary);
  if (!header) throw io_error(std::string("cannot open: ") + std::strerror(errno));
  // Teem 1.12 formats its error messages into a fixed buffer of about 1 KB without a bound (biff's
  // _biffMsgAddVL), quoting the header line it rejects: a longer line overflowed the stack (the
  // NRRD fuzzer's crash, a 1 KB "type:" line). The header's lines, up to the blank line that ends
  // it, are held to 512 bytes before Teem reads them.
  {
    constexpr std::size_t longest = 512;
    std::string line;
    while (std::getline(header, line) && !line.empty())
      if (line.size() > longest)
        throw bad("a header line of " + std::to_string(line.size()) + " bytes, more than " + std::to_string(longest) +
                  " (\"" + line.substr(0, 40) + "...\")");
  }
  // The header alone first: its sizes decide how much Teem allocates for the data, so a hostile
  // header (sizes of 1e6 per axis) is refused before anything is allocated.
  {
    NrrdGuard head;
    NrrdIoState* io = nrrdIoStateNew();
    if (!io) throw std::bad_alloc();
    io->skipData = AIR_TRUE;
    std::unique_ptr<NrrdIoState, decltype(&nrrdIoStateNix)> io_guard(io, &nrrdIoStateNix);
    if (nrrdLoad(head.get(), file.c_str(), io)) throw bad(teem_error());
    if (head.get()->dim != 3) throw bad("dimension " + std::to_string(head.get()->dim) + ", expected 3");
    double samples = 1;
    for (unsigned a = 0; a < 3; ++a) samples *= double(head.get()->axis[a].size);
    if (samples > max_samples)
      throw bad("the header's sizes give " + sample_count_text(samples) + " samples, more than this reader allocates (" +
                sample_count_text(max_samples) + "); refused");
    // Teem allocates the header's whole data size before reading a byte of it, so a 100-byte file
    // claiming 8e8 samples would cost 6.4 GB. The data must be able to hold what is claimed: raw
    // and hex need at least its bytes, text at least a byte per sample, and compressed data at
    // least 1/1100 of its bytes (deflate's largest ratio is about 1032:1).
    if (io->dataFNFormat) throw bad("detached data files named by a format string are not supported");
    double available = double(fs::file_size(file, ec));
    if (io->dataFNArr && io->dataFNArr->len > 0) {  // detached data, relative to the header's folder
      available = 0;
      for (unsigned k = 0; k < io->dataFNArr->len; ++k) {
        fs::path data = io->dataFN[k];
        if (data.is_relative()) data = file.parent_path() / data;
        const auto size = fs::file_size(data, ec);
        if (!ec) available += double(size);
      }
    }
    const NrrdEncoding* encoding = io->encoding;
    const bool text = encoding == nrrdEncodingAscii;
    const double need = text ? samples : samples * double(nrrdTypeSize[head.get()->type]);
    if (available * (encoding->isCompression ? 1100.0 : 1.0) < need)
      throw bad("the header claims " + std::to_string(std::uint64_t(samples)) + " " + airEnumStr(nrrdType, head.get()->type) +
                " samples in " + encoding->name + " encoding, but the data hold only " +
                std::to_string(std::uint64_t(available)) + " bytes; refused before allocating");
  }
  NrrdGuard in;
  // The file opens, so a failure here is a header or data problem. A data section shorter than the
  // header's sizes is one: Teem's raw reader fails on the short fread (other encodings likewise).
  if (nrrdLoad(in.get(), file.c_str(), nullptr)) throw bad(teem_error());
  const Nrrd* n = in.get();
  if (n->dim != 3) throw bad("dimension " + std::to_string(n->dim) + ", expected 3");
  if (n->type == nrrdTypeBlock || !n->data) throw bad("no scalar data");
  Volume volume;
  for (unsigned a = 0; a < 3; ++a) {
    if (nrrdKindSize(n->axis[a].kind) > 1)
      throw bad("axis " + std::to_string(a) + " is a " + airEnumStr(nrrdKind, n->axis[a].kind) + " axis, not scalar");
    if (n->axis[a].size == 0) throw bad("zero size on axis " + std::to_string(a));
    volume.size[a] = n->axis[a].size;
  }
  const auto [nx, ny, nz] = volume.size;
  volume.values.resize(nx * ny * nz);
  for (std::size_t s = 0; s < volume.values.size(); ++s) {
    volume.values[s] = nrrdDLookup[n->type](n->data, s);
    if (!std::isfinite(volume.values[s]))
      throw bad("non-finite sample " + to_text(volume.values[s]) + " at index " + std::to_string(s) +
                " (i, j, k) = (" + std::to_string(s % nx) + ", " + std::to_string(s / nx % ny) + ", " +
                std::to_string(s / nx / ny) + ")");
  }
  return volume;
}

void write_nrrd(const fs::path& file, const Volume& volume) {
  const auto& [nx, ny, nz] = volume.size;
  if (nx == 0 || ny == 0 || nz == 0 || volume.values.size() != nx * ny * nz)
    throw std::invalid_argument(where("write_nrrd", file) + "volume of " + std::to_string(nx) + " x " +
                                std::to_string(ny) + " x " + std::to_string(nz) + " holds " +
                                std::to_string(volume.values.size()) + " values");
  NrrdGuard out(false);
  std::size_t sizes[3] = {nx, ny, nz};
  // Teem only reads through this pointer while saving; wrapping avoids copying a large volume.
  if (nrrdWrap_nva(out.get(), const_cast<double*>(volume.values.data()), nrrdTypeDouble, 3, sizes))
    throw std::runtime_error(where("write_nrrd", file) + teem_error());
  NrrdIoState* io = nrrdIoStateNew();
  if (!io) throw std::bad_alloc();
  // Set explicitly, since Teem otherwise picks the format from the (".tmp") file name.
  io->format = nrrdFormatNRRD;
  io->encoding = nrrdEncodingRaw;
  io->detachedHeader = AIR_FALSE;
  write_through_temporary("write_nrrd", file, [&](const fs::path& tmp) {
    const bool failed = nrrdSave(tmp.c_str(), out.get(), io) != 0;
    nrrdIoStateNix(io);
    if (failed) throw std::runtime_error(teem_error());
  });
}

}  // namespace vrquad
