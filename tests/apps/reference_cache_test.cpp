// The reference cache: keys name everything that determines a render, entries are reused,
// and a damaged entry is detected and rendered again, never used.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "apps/lib/learn/reference_cache.h"
#include "apps/lib/learn/shader_setup.h"

namespace st {
namespace {

namespace fs = std::filesystem;

TEST(ReferenceKeyTest, EveryFieldChangesTheKey) {
  ReferenceKey a;
  a.scene_hash = "abc";
  a.image_width = 64;
  a.image_height = 48;
  a.width = a.height = 8;
  a.spp = 16;
  const std::string base = reference_key_text(a);
  auto differs = [&](auto change) {
    ReferenceKey b = a;
    change(b);
    return reference_key_text(b) != base;
  };
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.scene_hash = "abd"; }));
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.camera.position.x = 1e-6f; }));
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.camera.angles.z = 0.5f; }));
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.time = 0.25f; }));
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.x0 = 8; }));
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.y0 = 8; }));
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.width = 9; }));
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.spp = 17; }));
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.sigma = 0.3f; }));
  EXPECT_TRUE(differs([](ReferenceKey& k) { k.seed = 2; }));
}

TEST(ReferenceCacheTest, ReusesEntriesAndReplacesDamagedOnes) {
  const DenoiseScene scene = load_denoise_scene(std::string(SHADETRACE_SOURCE_DIR) + "/tests/apps/data/tiny_stripes.glsl");
  const auto view = scene.views("train", 1, 3)[0];
  ReferenceKey key{scene.scene_hash, view.camera, view.time, scene.settings.image_width, scene.settings.image_height, 8, 8, 16, 16, 8, 0.5f, 4};
  const fs::path dir = fs::temp_directory_path() / ("shadetrace_refcache_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ReferenceCache cache(dir.string());
  EXPECT_FALSE(cache.contains(key));
  bool rendered = false;
  const std::vector<float> first = cache.get(key, *scene.renderer, 1, &rendered);
  EXPECT_TRUE(rendered);
  EXPECT_TRUE(cache.contains(key));
  ASSERT_EQ(first.size(), size_t(3) * 16 * 16);
  EXPECT_EQ(cache.get(key, *scene.renderer, 1, &rendered), first);
  EXPECT_FALSE(rendered);
  // A truncated file (as a crash in the middle of a non-atomic copy would leave) is not used.
  fs::resize_file(cache.path_for(key), 100);
  EXPECT_FALSE(cache.contains(key));
  EXPECT_EQ(cache.get(key, *scene.renderer, 1, &rendered), first);
  EXPECT_TRUE(rendered);
  EXPECT_TRUE(cache.contains(key));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace st
