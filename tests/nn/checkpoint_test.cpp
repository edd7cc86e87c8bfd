// SPDX-License-Identifier: MIT
#include "nn/checkpoint.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <csignal>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "nn/batch_norm.h"
#include "nn/model.h"
#include "test_util.h"

namespace st {
namespace {

namespace fs = std::filesystem;

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("st_nn_ckpt_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    config_.input_channels = 7;
    config_.first_width = 5;
    config_.width = 4;
    config_.init = InitScheme::Xavier;
    config_.seed = 1;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::vector<uint8_t> read(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
  }
  void write(const std::string& p, const std::vector<uint8_t>& bytes) {
    std::ofstream out(p, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  }
  // Trained a little, so the parameters and the Adam moments are non-trivial.
  void train_steps(DenoiseNet& net, Adam& adam, int steps) {
    Tensor x = test::random_tensor(1, 7, 36, 34, 2);
    for (int i = 0; i < steps; ++i) {
      Tensor y = net.forward(x);
      adam.zero_grad();
      net.backward(test::random_like(y, 3 + i));
      adam.step();
    }
  }
  static std::vector<float> flat(Module& m) {
    std::vector<float> all;
    for (Parameter* p : m.parameters()) all.insert(all.end(), p->value.data(), p->value.data() + p->value.size());
    return all;
  }
  // Expects load to throw a runtime_error whose message contains `needle`, leaving `net` untouched.
  void expect_load_error(const std::string& p, const std::string& needle) {
    DenoiseNet net(config_);
    const auto before = flat(net);
    try {
      load_checkpoint(p, net);
      ADD_FAILURE() << "loading " << p << " did not throw";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "message must name the file: " << e.what();
    }
    EXPECT_EQ(flat(net), before);
  }

  fs::path dir_;
  DenoiseNetConfig config_;
};

TEST_F(CheckpointTest, RoundTripRestoresWeightsOptimiserAndMetadata) {
  DenoiseNet net(config_);
  Adam adam(net.parameters());
  train_steps(net, adam, 2);
  const CheckpointMetadata meta = {{"shader_hash", "abc123"}, {"epoch", "17"}, {"whitening", "w.bin"}, {"empty", ""}};
  save_checkpoint(path("a.ckpt"), net, &adam, meta);

  DenoiseNetConfig other = config_;
  other.seed = 99;  // different initial weights
  DenoiseNet loaded(other);
  Adam loaded_adam(loaded.parameters());
  EXPECT_EQ(load_checkpoint(path("a.ckpt"), loaded, &loaded_adam), meta);
  EXPECT_EQ(flat(loaded), flat(net));
  EXPECT_EQ(loaded_adam.step_count(), 2);
  for (size_t i = 0; i < adam.first_moments().size(); ++i) {
    EXPECT_EQ(0, std::memcmp(loaded_adam.first_moments()[i].data(), adam.first_moments()[i].data(),
                             adam.first_moments()[i].size() * 4));
    EXPECT_EQ(0, std::memcmp(loaded_adam.second_moments()[i].data(), adam.second_moments()[i].data(),
                             adam.second_moments()[i].size() * 4));
  }
  // Continuing from the checkpoint gives exactly the run that never stopped.
  train_steps(net, adam, 1);
  train_steps(loaded, loaded_adam, 1);
  EXPECT_EQ(flat(loaded), flat(net));

  CheckpointInfo info = read_checkpoint_info(path("a.ckpt"));
  EXPECT_EQ(info.version, 1u);
  EXPECT_EQ(info.architecture, net.describe());
  EXPECT_EQ(parse_denoise_net_description(info.architecture).input_channels, 7);
  EXPECT_EQ(info.metadata, meta);
  EXPECT_TRUE(info.has_optimizer);
  EXPECT_EQ(info.tensor_names.front(), "layer1.weight");
  // Atomic write: nothing but the checkpoint is left in the folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(CheckpointTest, WithoutOptimiserAndWithBuffers) {
  struct BnModule : Module {
    BatchNorm2d bn{3, "bn"};
    std::string describe() const override { return "bn-test"; }
    std::vector<Parameter*> parameters() override { return bn.parameters(); }
    std::vector<std::pair<std::string, Tensor*>> buffers() override { return bn.buffers(); }
  } a, b;
  a.bn.forward(test::random_tensor(2, 3, 4, 4, 5, 0, 3), true);
  save_checkpoint(path("bn.ckpt"), a, nullptr, {});
  EXPECT_FALSE(read_checkpoint_info(path("bn.ckpt")).has_optimizer);
  load_checkpoint(path("bn.ckpt"), b);
  EXPECT_EQ(0, std::memcmp(a.bn.running_mean().data(), b.bn.running_mean().data(), 12));
  EXPECT_EQ(0, std::memcmp(a.bn.running_var().data(), b.bn.running_var().data(), 12));
}

TEST_F(CheckpointTest, MissingFileIsAClearError) { expect_load_error(path("nope.ckpt"), "cannot open"); }

TEST_F(CheckpointTest, EveryTruncationIsDetected) {
  DenoiseNet net(config_);
  Adam adam(net.parameters());
  save_checkpoint(path("a.ckpt"), net, &adam, {{"k", "v"}});
  const auto bytes = read(path("a.ckpt"));
  // Every prefix length near the ends, and a spread through the middle.
  std::vector<size_t> lengths;
  for (size_t n = 0; n < 64; ++n) lengths.push_back(n);
  for (size_t n = 64; n < bytes.size(); n += bytes.size() / 97 + 1) lengths.push_back(n);
  for (size_t n = bytes.size() - 16; n < bytes.size(); ++n) lengths.push_back(n);
  for (size_t n : lengths) {
    write(path("t.ckpt"), std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(n)));
    DenoiseNet target(config_);
    EXPECT_THROW(load_checkpoint(path("t.ckpt"), target), std::runtime_error) << "prefix of " << n << " bytes";
  }
  write(path("t.ckpt"), std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(bytes.size() / 2)));
  expect_load_error(path("t.ckpt"), "truncated");
}

TEST_F(CheckpointTest, CorruptedBytesAreDetected) {
  DenoiseNet net(config_);
  save_checkpoint(path("a.ckpt"), net, nullptr, {{"k", "v"}});
  const auto bytes = read(path("a.ckpt"));
  for (size_t pos = 20; pos < bytes.size(); pos += bytes.size() / 53 + 1) {
    auto bad = bytes;
    bad[pos] ^= 0x10;
    write(path("c.ckpt"), bad);
    DenoiseNet target(config_);
    EXPECT_THROW(load_checkpoint(path("c.ckpt"), target), std::runtime_error) << "byte " << pos;
  }
  auto bad = bytes;
  bad[bytes.size() / 2] ^= 1;
  write(path("c.ckpt"), bad);
  expect_load_error(path("c.ckpt"), "checksum");
  bad = bytes;
  bad[0] = 'X';
  write(path("c.ckpt"), bad);
  expect_load_error(path("c.ckpt"), "bad magic");
  bad = bytes;
  bad[8] = 7;  // version
  write(path("c.ckpt"), bad);
  expect_load_error(path("c.ckpt"), "unsupported version 7");
  bad = bytes;
  bad.push_back(0);
  write(path("c.ckpt"), bad);
  expect_load_error(path("c.ckpt"), "unexpected bytes");
}

TEST_F(CheckpointTest, ArchitectureMismatchIsRejected) {
  DenoiseNetConfig wider = config_;
  wider.first_width = 6;
  DenoiseNet net(wider);
  save_checkpoint(path("w.ckpt"), net, nullptr, {});
  expect_load_error(path("w.ckpt"), "architecture mismatch");
}

// A process killed while it writes a checkpoint (here by the file size limit: SIGXFSZ, at a
// deterministic point of the write) leaves the previous checkpoint as it was and nothing else.
TEST_F(CheckpointTest, AKilledWriteLeavesNothingBehind) {
  DenoiseNet net(config_);
  save_checkpoint(path("k.ckpt"), net, nullptr, {{"which", "first"}});
  const auto before = std::filesystem::file_size(path("k.ckpt"));
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const rlimit limit{4096, 4096};
    setrlimit(RLIMIT_FSIZE, &limit);
    DenoiseNet other(config_);
    save_checkpoint(path("k.ckpt"), other, nullptr, {{"which", "second"}});
    _exit(0);  // not reached: the write passes the limit
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGXFSZ) << status;
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(path("k.ckpt")).parent_path()))
    names.push_back(e.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"k.ckpt"});
  EXPECT_EQ(std::filesystem::file_size(path("k.ckpt")), before);
  EXPECT_EQ(read_checkpoint_info(path("k.ckpt")).metadata.at("which"), "first");
}

TEST_F(CheckpointTest, UnwritablePathIsAClearError) {
  DenoiseNet net(config_);
  EXPECT_THROW(save_checkpoint(path("no/such/dir/a.ckpt"), net, nullptr, {}), std::runtime_error);
}

}  // namespace
}  // namespace st
