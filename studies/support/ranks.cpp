#include "ranks.hpp"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#if VRQUAD_HAVE_MPI
#include <mpi.h>
#endif

namespace vrquad::studies {

namespace {
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

#if VRQUAD_HAVE_MPI
void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}
// MPI counts are ints: a message goes in pieces of at most 1 GiB.
constexpr std::size_t piece = std::size_t(1) << 30;
#endif
}  // namespace

Ranks& Ranks::world() {
  static Ranks ranks;
  return ranks;
}

Ranks::Ranks() {
#if VRQUAD_HAVE_MPI
  if (!launched_by_mpi()) return;
  check(MPI_Init(nullptr, nullptr), "MPI_Init");
  initialized_ = true;
  check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
#else
  (void)launched_by_mpi;
#endif
}

Ranks::~Ranks() {
#if VRQUAD_HAVE_MPI
  if (initialized_) MPI_Finalize();
#endif
}

void Ranks::send_to_root(const std::string& bytes) const {
#if VRQUAD_HAVE_MPI
  std::uint64_t length = bytes.size();
  check(MPI_Send(&length, 1, MPI_UINT64_T, 0, 0, MPI_COMM_WORLD), "MPI_Send");
  for (std::size_t at = 0; at < bytes.size(); at += piece)
    check(MPI_Send(bytes.data() + at, int(std::min(piece, bytes.size() - at)), MPI_BYTE, 0, 1, MPI_COMM_WORLD), "MPI_Send");
#else
  (void)bytes;
  throw std::logic_error("Ranks::send_to_root: a build without MPI has no other rank");
#endif
}

std::string Ranks::receive_from(int rank) const {
#if VRQUAD_HAVE_MPI
  std::uint64_t length = 0;
  check(MPI_Recv(&length, 1, MPI_UINT64_T, rank, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
  std::string bytes(length, '\0');
  for (std::size_t at = 0; at < bytes.size(); at += piece)
    check(MPI_Recv(bytes.data() + at, int(std::min(piece, bytes.size() - at)), MPI_BYTE, rank, 1, MPI_COMM_WORLD,
                   MPI_STATUS_IGNORE),
          "MPI_Recv");
  return bytes;
#else
  (void)rank;
  throw std::logic_error("Ranks::receive_from: a build without MPI has no other rank");
#endif
}

int Ranks::broadcast(int value) const {
#if VRQUAD_HAVE_MPI
  if (initialized_) check(MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
#endif
  return value;
}

void Ranks::abort(int status) const {
#if VRQUAD_HAVE_MPI
  if (initialized_) MPI_Abort(MPI_COMM_WORLD, status);
#endif
  std::exit(status);
}

void pack(std::string& out, const std::string& field) {
  const std::uint64_t length = field.size();
  out.append(reinterpret_cast<const char*>(&length), sizeof length);
  out += field;
}

std::string unpack(const std::string& in, std::size_t& at) {
  std::uint64_t length = 0;
  if (in.size() - at < sizeof length) throw std::runtime_error("a message from another rank ends early");
  std::memcpy(&length, in.data() + at, sizeof length);
  at += sizeof length;
  if (in.size() - at < length) throw std::runtime_error("a message from another rank ends early");
  std::string field = in.substr(at, length);
  at += length;
  return field;
}

}  // namespace vrquad::studies
