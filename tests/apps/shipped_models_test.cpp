// The models shipped under models/ (what the README's first command runs) still load: infer
// refuses a model whose shader, settings or trace passes have changed since it was trained,
// so a change to any of them must come with retrained models, and this test says so.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "apps/lib/atomic_file.h"
#include "runtime/exr_io.h"
#include "tests/apps/train_fixture.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using namespace testing_train;

TEST(ShippedModels, EveryOneStillDenoisesItsShader) {
  const fs::path models = fs::path(SHADETRACE_SOURCE_DIR) / "models";
  const std::string outs = fresh_dir("shipped_models");
  fs::create_directories(outs);
  int seen = 0;
  for (const auto& shader : fs::directory_iterator(models)) {
    if (!shader.is_directory()) continue;
    for (const char* features : {"rgbx", "trace"}) {
      const fs::path model = shader.path() / features;
      SCOPED_TRACE(model.string());
      ASSERT_TRUE(fs::exists(model / "config.json")) << "each shader ships ours and RGBx";
      const std::string out = outs + "/" + shader.path().filename().string() + "_" + features;
      ASSERT_EQ(run(kInfer + " --model " + model.string() + " --test-set similar --index 1 --no-supersampling -o " +
                    out + ".exr > " + out + ".log 2>&1"),
                0)
          << read_file(out + ".log");
      const Frame image = read_exr(out + ".exr");
      ASSERT_FALSE(image.color.empty());
      for (float v : image.color) ASSERT_TRUE(std::isfinite(v));
      ++seen;
    }
  }
  EXPECT_GE(seen, 4);  // mandelbrot and mandelbulb, ours and RGBx
}

}  // namespace
}  // namespace st
