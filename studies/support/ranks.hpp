#pragma once
// The processes of one `vrquad reproduce` run: MPI's ranks when an MPI launcher started it (mpirun,
// mpiexec, srun --mpi=pmix), else the one process. A build without MPI (VRQUAD_MPI off, or no Open
// MPI found) is always the one process. What a rank computes and writes is as in a one-process run;
// only the bytes of its results travel, to rank 0, which writes them where that run would have.
#include <cstddef>
#include <string>

namespace vrquad::studies {

class Ranks {
 public:
  // MPI is initialized here, once, when the environment shows a launcher (Open MPI's mpirun sets
  // OMPI_COMM_WORLD_SIZE, PMIx launchers PMIX_RANK, PMI-1/2 ones PMI_RANK); finalized at exit.
  static Ranks& world();
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }

  // Rank r != 0 sends `bytes` to rank 0; rank 0 receives them from each rank 1 .. size-1 in turn.
  void send_to_root(const std::string& bytes) const;
  std::string receive_from(int rank) const;
  // Rank 0's value, on every rank.
  int broadcast(int value) const;
  // Ends every rank with this exit status (MPI_Abort); in one process, std::exit.
  [[noreturn]] void abort(int status) const;

  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;
  ~Ranks();

 private:
  Ranks();
  int rank_ = 0, size_ = 1;
  bool initialized_ = false;
};

// A message as a sequence of fields: pack appends one (its length, then its bytes), unpack reads the
// one at `at` and moves past it; std::runtime_error when the message ends inside a field.
void pack(std::string& out, const std::string& field);
std::string unpack(const std::string& in, std::size_t& at);

}  // namespace vrquad::studies
