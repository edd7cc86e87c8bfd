#include "apps/lib/learn/ranks.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include "nn/layer.h"

#ifdef SHADETRACE_HAVE_MPI
#define OMPI_SKIP_MPICXX 1  // the C API only: the C++ bindings need a library of their own
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace st {
namespace {

Ranks& mutable_world() {
  static Ranks world;
  return world;
}

// The launchers of Open MPI, MPICH and Slurm announce the rank count in the environment.
bool launched_by_mpirun() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(name)) return true;
  return false;
}

}  // namespace

const Ranks& Ranks::world() { return mutable_world(); }

bool ranks_have_mpi() {
#ifdef SHADETRACE_HAVE_MPI
  return true;
#else
  return false;
#endif
}

void start_ranks(int* argc, char*** argv, bool force) {
  if (!force && !launched_by_mpirun()) return;
#ifdef SHADETRACE_HAVE_MPI
  int started = 0;
  MPI_Initialized(&started);
  if (!started) {
    MPI_Init(argc, argv);
    std::atexit([] {
      int finalized = 0;
      MPI_Finalized(&finalized);
      if (!finalized) MPI_Finalize();
    });
  }
  Ranks& w = mutable_world();
  MPI_Comm_rank(MPI_COMM_WORLD, &w.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &w.size_);
  w.mpi_ = true;
#else
  (void)argc, (void)argv;
  if (force || launched_by_mpirun())
    throw std::runtime_error("this build of shadetrace has no MPI (install libopenmpi-dev and rebuild)");
#endif
}

void Ranks::barrier() const {
#ifdef SHADETRACE_HAVE_MPI
  if (mpi_) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

void Ranks::sum(std::span<float> values) const {
#ifdef SHADETRACE_HAVE_MPI
  if (mpi_ && size_ > 1)
    MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_FLOAT, MPI_SUM, MPI_COMM_WORLD);
#else
  (void)values;
#endif
}

void Ranks::sum(std::span<double> values) const {
#ifdef SHADETRACE_HAVE_MPI
  if (mpi_ && size_ > 1)
    MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
#else
  (void)values;
#endif
}

bool Ranks::broadcast(bool value) const {
#ifdef SHADETRACE_HAVE_MPI
  if (mpi_ && size_ > 1) {
    int v = value;
    MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
    return v != 0;
  }
#endif
  return value;
}

std::vector<std::string> Ranks::gather_to_root(const std::string& mine) const {
#ifdef SHADETRACE_HAVE_MPI
  if (mpi_ && size_ > 1) {
    if (mine.size() > size_t(INT_MAX)) throw std::runtime_error("gather_to_root: more than 2 GiB from one rank");
    const int n = int(mine.size());
    std::vector<int> sizes(root() ? size_t(size_) : 0), offsets;
    MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::string all;
    if (root()) {
      int64_t total = 0;
      for (int s : sizes) offsets.push_back(int(total)), total += s;
      if (total > INT_MAX) throw std::runtime_error("gather_to_root: more than 2 GiB in all");
      all.resize(size_t(total));
    }
    MPI_Gatherv(mine.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
    std::vector<std::string> parts;
    for (size_t r = 0; r < sizes.size(); ++r) parts.push_back(all.substr(size_t(offsets[r]), size_t(sizes[r])));
    return parts;
  }
#endif
  return {mine};
}

void sum_gradients(const Ranks& ranks, const std::vector<Parameter*>& parameters, double share_weight,
                   std::vector<float>& buffer) {
  size_t total = 0;
  for (const Parameter* p : parameters) total += p->grad.size();
  buffer.resize(total);
  size_t at = 0;
  for (const Parameter* p : parameters) {
    for (size_t i = 0; i < p->grad.size(); ++i) buffer[at + i] = float(p->grad.data()[i] * share_weight);
    at += p->grad.size();
  }
  ranks.sum(buffer);
  at = 0;
  for (Parameter* p : parameters) {
    std::copy_n(buffer.data() + at, p->grad.size(), p->grad.data());
    at += p->grad.size();
  }
}

void Ranks::abort_all(int exit_status) const {
#ifdef SHADETRACE_HAVE_MPI
  if (mpi_ && size_ > 1) MPI_Abort(MPI_COMM_WORLD, exit_status);
#endif
  std::_Exit(exit_status);
}

}  // namespace st
