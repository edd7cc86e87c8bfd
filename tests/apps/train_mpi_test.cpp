// Data-parallel training over MPI (apps/lib/learn/ranks.h): `mpirun -np 2 train` computes
// what one process computes, up to the order of the gradient sums; a run resumes across
// rank counts; a rank that dies ends the run, and the rerun goes on from the checkpoint.
// Skipped in a build without MPI.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/ranks.h"
#include "nn/checkpoint.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using testing_train::fresh_dir;
using testing_train::kTrain;
using testing_train::parameters_of;

#ifdef SHADETRACE_MPIEXEC
const std::string kMpirun = std::string(SHADETRACE_MPIEXEC) + " --allow-run-as-root --oversubscribe";
#else
const std::string kMpirun;
#endif
// Four 8x8 tiles in batches of 2: two steps per epoch, one tile of each batch per rank.
const std::string kArgs = " --shader " + std::string(SHADETRACE_SOURCE_DIR) +
                          "/tests/apps/data/tiny_stripes.glsl --preset quick --images 2 --tiles 4 --tile-size 8"
                          " --batch 2 --spp 4 --threads 1";

int run(const std::string& command) { return testing_train::run(command + " > /dev/null 2>&1"); }

std::string train(int ranks, const std::string& out, int epochs, const std::string& extra = "") {
  return (ranks > 1 ? kMpirun + " -np " + std::to_string(ranks) + " " : "") + kTrain + kArgs + " --epochs " +
         std::to_string(epochs) + " --out " + out + extra;
}

// The largest difference relative to the largest weight: the sums of two ranks' shares
// round differently from one rank's sum over the whole batch, and Adam carries that on.
double relative_difference(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double diff = 0, scale = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    diff = std::max(diff, double(std::abs(a[i] - b[i])));
    scale = std::max(scale, double(std::abs(a[i])));
  }
  return diff / scale;
}

constexpr double kReductionOrder = 1e-4;

class TrainMpi : public testing::Test {
 protected:
  void SetUp() override {
    if (!ranks_have_mpi() || kMpirun.empty()) GTEST_SKIP() << "built without MPI";
    // A machine where mpirun cannot start two local processes at all (no shared memory, a
    // container without the launcher's needs) cannot run these; say so rather than fail.
    static const bool launcher_works = run(kMpirun + " -np 2 true") == 0;
    if (!launcher_works) GTEST_SKIP() << kMpirun << " -np 2 true fails on this machine";
  }
};

TEST_F(TrainMpi, TwoRanksComputeWhatOneComputes) {
  const std::string one = fresh_dir("mpi_one"), two = fresh_dir("mpi_two");
  ASSERT_EQ(run(train(1, one, 2)), 0);
  ASSERT_EQ(run(train(2, two, 2)), 0);
  const std::vector<float> a = parameters_of(one + "/last.ckpt"), b = parameters_of(two + "/last.ckpt");
  EXPECT_LT(relative_difference(a, b), kReductionOrder);
  EXPECT_NE(a, std::vector<float>(a.size(), 0.0f));
  // The whitening statistics, computed by tile shards, are the very bits of one process's.
  EXPECT_EQ(read_file(one + "/whitening.txt"), read_file(two + "/whitening.txt"));
  EXPECT_EQ(read_checkpoint_info(two + "/last.ckpt").optimizer_step, 4);
  // One writer: no temporary files left by a second rank.
  for (const auto& e : fs::recursive_directory_iterator(two)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos);
}

TEST_F(TrainMpi, ARunResumesAcrossRankCounts) {
  const std::string straight = fresh_dir("mpi_straight"), resumed = fresh_dir("mpi_resumed");
  ASSERT_EQ(run(train(1, straight, 3)), 0);
  ASSERT_EQ(run(train(2, resumed, 2)), 0);  // two epochs at R = 2 ...
  ASSERT_EQ(run(train(1, resumed, 3)), 0);  // ... the third at R = 1
  EXPECT_EQ(read_checkpoint_info(resumed + "/last.ckpt").optimizer_step, 6);
  EXPECT_LT(relative_difference(parameters_of(straight + "/last.ckpt"), parameters_of(resumed + "/last.ckpt")),
            kReductionOrder);
}

// Rank 1 dies abruptly in the second epoch: mpirun ends rank 0 too (it would otherwise wait
// for rank 1's gradients forever) with a non-zero status, and the rerun finishes the run
// from the first epoch's checkpoint.
TEST_F(TrainMpi, ARankThatDiesEndsTheRunAndTheRerunResumes) {
  const std::string dir = fresh_dir("mpi_killed"), straight = fresh_dir("mpi_killed_straight");
  const std::string rank_one_dies =
      kMpirun + " -np 2 sh -c '[ \"$OMPI_COMM_WORLD_RANK\" = 1 ] && set -- --stop-after-steps 3; exec " + kTrain +
      kArgs + " --epochs 3 --out " + dir + " \"$@\"'";
  EXPECT_NE(run("timeout 120 " + rank_one_dies), 0);
  EXPECT_NE(run("timeout 120 " + rank_one_dies), 124) << "the run must end, not hang";
  ASSERT_TRUE(fs::exists(dir + "/last.ckpt"));
  ASSERT_EQ(run(train(2, dir, 3)), 0);
  ASSERT_EQ(run(train(1, straight, 3)), 0);
  EXPECT_LT(relative_difference(parameters_of(straight + "/last.ckpt"), parameters_of(dir + "/last.ckpt")),
            kReductionOrder);
}

}  // namespace
}  // namespace st
