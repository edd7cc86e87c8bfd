// The processes of one training run: one process, or the R ranks `mpirun -np R train ...`
// starts (Open MPI; a build without MPI has only the first). Each rank renders and trains on
// its share of every batch; gradients are summed across ranks before one identical Adam step
// on every rank; rank 0 alone writes the model directory (docs/ARCHITECTURE.md, "Training
// on several machines").
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace st {

struct Parameter;

class Ranks {
 public:
  // MPI_COMM_WORLD once start_ranks has started MPI, otherwise the single process.
  static const Ranks& world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  // Does element i of a list of n belong to this rank? (i mod size == rank)
  bool owns(size_t i) const { return i % size_t(size_) == size_t(rank_); }

  void barrier() const;
  // Sums every rank's values element-wise, in place on each rank.
  void sum(std::span<float> values) const;
  void sum(std::span<double> values) const;
  // Rank 0's value, on every rank.
  bool broadcast(bool value) const;
  // On rank 0, every rank's bytes in rank order; on the others, nothing.
  std::vector<std::string> gather_to_root(const std::string& mine) const;
  // Ends every rank of the run (a failure on one rank must not leave the others waiting).
  [[noreturn]] void abort_all(int exit_status) const;

 private:
  friend void start_ranks(int* argc, char*** argv, bool force);
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
};

// Sums the ranks' gradients of `parameters`, each rank's weighted by its share of the batch,
// so that every rank holds the gradient of the mean loss over the whole batch (up to
// summation order). `buffer` is scratch (one reduction for all parameters).
void sum_gradients(const Ranks& ranks, const std::vector<Parameter*>& parameters, double share_weight,
                   std::vector<float>& buffer);

// Starts MPI when this process was launched by mpirun (or when `force`), and arranges that
// it is finalised at exit. Throws std::runtime_error when MPI is asked for (force) but the
// build has none.
void start_ranks(int* argc, char*** argv, bool force = false);

// Whether this build can run over MPI.
bool ranks_have_mpi();

}  // namespace st
