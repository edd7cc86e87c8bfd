// infer --frames (paper Appendix F's test): a sequence at t0 + i/30, one EXR per frame, an
// animated GIF of 1 spp | ours | reference, the last frame's errors and the adjacent-frame
// differences; a failure leaves no output.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "runtime/exr_io.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using namespace testing_train;

TEST(InferFrames, WritesTheSequenceItsAnimationAndItsTemporalFigures) {
  const std::string model = fresh_dir("frames_model"), outs = fresh_dir("frames_out");
  train_denoiser(tiny_config(), model, one_thread());
  fs::create_directories(outs);
  const std::string infer = kInfer + " --model " + model + " --test-set similar --threads 1 --no-supersampling";
  ASSERT_EQ(run(infer + " --frames 3 -o " + outs + "/seq.exr --png " + outs + "/seq.png --animation " + outs +
                "/seq.gif --ref-cache " + outs + "/refs --metrics-json " + outs + "/seq.json > " + outs + "/log.txt"),
            0)
      << read_file(outs + "/log.txt");
  std::vector<std::vector<float>> frames;
  for (const char* f : {"seq_000", "seq_001", "seq_002"}) {
    EXPECT_TRUE(fs::exists(outs + "/" + f + ".png")) << f;
    frames.push_back(read_exr(outs + "/" + f + ".exr").color);
  }
  EXPECT_NE(frames[0], frames[2]);  // the scene moves (and the noise is each frame's own)
  const nlohmann::json report = nlohmann::json::parse(read_file(outs + "/seq.json"));
  ASSERT_EQ(report.at("frames").size(), 3u);
  EXPECT_NEAR(report["frames"][1]["time"].get<double>() - report["frames"][0]["time"].get<double>(), 1.0 / 30, 1e-6);
  EXPECT_GT(report.at("ours_adjacent_mse").get<double>(), 0);
  EXPECT_GT(report.at("reference_adjacent_mse").get<double>(), 0);
  EXPECT_EQ(report.at("last_frame"), report["frames"][2]["ours"]);

  // Three subimages of 1 spp | ours | reference, each as wide as three frames.
  auto gif = OIIO::ImageInput::open(outs + "/seq.gif");
  ASSERT_TRUE(gif);
  int subimages = 0;
  while (gif->seek_subimage(subimages, 0)) {
    EXPECT_EQ(gif->spec().width, 3 * read_exr(outs + "/seq_000.exr").width);
    ++subimages;
  }
  EXPECT_EQ(subimages, 3);
  gif->close();

  // One image's options are refused before any work; nothing is written.
  EXPECT_NE(run(infer + " --frames 3 -o " + outs + "/other.exr --metrics-csv " + outs + "/m.csv --ref-cache " + outs +
                "/refs > /dev/null 2>&1"),
            0);
  EXPECT_FALSE(fs::exists(outs + "/other_000.exr"));
  fs::remove_all(model);
  fs::remove_all(outs);
}

}  // namespace
}  // namespace st
