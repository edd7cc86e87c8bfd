// What data-parallel training costs over MPI (apps/lib/learn/ranks.h): per rank, the network
// step (forward + backward + Adam) on its share of a batch, and the sum of the gradients
// across ranks; from them, the time of one epoch at R ranks for the paper's protocol
// (docs/ARCHITECTURE.md, "Training on several machines").
//
//   bench_mpi_step [tile] [batch] [reps]                     one process
//   mpirun -np R bench_mpi_step [tile] [batch] [reps]        R ranks (one thread each)
//
// Defaults: 128x128 tiles (plus the 16-pixel margins), a batch of 6, 5 repetitions; the Fig. 3
// network with N = 200. Rank 0 prints the medians.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "apps/lib/learn/ranks.h"
#include "nn/adam.h"
#include "nn/loss.h"
#include "nn/model.h"
#include "nn/parallel.h"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  st::start_ranks(&argc, &argv);
  const st::Ranks& ranks = st::Ranks::world();
  const int tile = argc > 1 ? std::atoi(argv[1]) : 128, batch = argc > 2 ? std::atoi(argv[2]) : 6;
  const int reps = argc > 3 ? std::max(1, std::atoi(argv[3])) : 5;
  if (ranks.size() > 1) st::set_nn_threads(1);
  int share = 0;
  for (int b = 0; b < batch; ++b) share += ranks.owns(size_t(b));

  st::DenoiseNet net(st::DenoiseNetConfig{});
  std::vector<st::Parameter*> params = net.parameters();
  st::Adam adam(params, st::AdamOptions{});
  const int window = tile + 2 * st::DenoiseNet::kReceptiveRadius;
  st::Tensor input(share, 200, window, window), target(share, 3, tile, tile);
  for (size_t i = 0; i < input.size(); ++i) input.data()[i] = float((i * 2654435761u) % 1000) / 1000.0f - 0.5f;
  for (size_t i = 0; i < target.size(); ++i) target.data()[i] = 0.5f;
  size_t count = 0;
  for (const st::Parameter* p : params) count += p->grad.size();
  std::vector<float> gradients(count, 1.0f);

  std::vector<double> step, reduce;
  for (int r = 0; r < reps + 1; ++r) {  // the first round warms up
    ranks.barrier();
    auto t0 = Clock::now();
    const st::LossResult loss = st::l2_loss(net.forward(input), target);
    net.backward(loss.grad);
    adam.step();
    adam.zero_grad();
    const double s = seconds_since(t0);
    ranks.barrier();
    t0 = Clock::now();
    ranks.sum(gradients);
    const double a = seconds_since(t0);
    if (r > 0) step.push_back(s), reduce.push_back(a);
  }
  if (!ranks.root()) return 0;
  const double per_tile = median(step) / share;
  std::printf("ranks %d, threads per rank %s, %zu parameters, batch %d of %dx%d tiles (%d on rank 0)\n", ranks.size(),
              ranks.size() > 1 ? "1" : "all", count, batch, tile, tile, share);
  std::printf("network step of rank 0's share: median %.1f ms (%.1f ms per tile)\n", 1e3 * median(step), 1e3 * per_tile);
  std::printf("sum of the gradients over the ranks: median %.3f ms (%.1f%% of the step)\n", 1e3 * median(reduce),
              100 * median(reduce) / median(step));
  // The paper's protocol: 200 steps per epoch of 6 tiles of 320x320 (352x352 with margins).
  const double paper_tile = per_tile * (352.0 * 352.0) / (double(window) * window);
  const int paper_share = (6 + ranks.size() - 1) / ranks.size();
  std::printf("estimated network time of one paper epoch (200 steps of 6 tiles of 320^2) at %d ranks: %.0f s\n",
              ranks.size(), 200 * (paper_share * paper_tile + median(reduce)));
  return 0;
}
