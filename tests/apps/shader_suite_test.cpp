// The shader suite: settings files parse and point at real files, every shader and
// simplified variant compiles with the RGBx aux outputs its settings promise (channel
// counts of docs/REPRODUCTION.md §14), its loops carry the reference's trace classes, the
// texture generator is deterministic and reproduces the committed textures, and bad
// settings give clear errors naming the file and the key.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "apps/lib/image/texture_gen.h"
#include "apps/lib/shader_settings.h"
#include "compiler/compile.h"
#include "runtime/camera_sampler.h"
#include "runtime/image_io.h"
#include "runtime/render.h"
#include "runtime/texture.h"

namespace st {
namespace {

const std::string kShaders = std::string(SHADETRACE_SOURCE_DIR) + "/shaders/";
const std::vector<std::string> kSuite = {"mandelbrot", "bricks", "trippy_heart", "mandelbulb", "gear", "oceanic", "venice",
                                         "texture_maps"};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Compiles a suite shader; skips (saying why) while the compiler front end is not built.
std::optional<Program> compile_or_skip(const std::string& path, std::string* skip_reason) {
  CompileResult r = compile_file(path);
  if (!r.ok()) {
    const std::string text = r.format_diagnostics();
    if (text.find("front end is still being built") != std::string::npos) {
      *skip_reason = "compiler front end not built yet";
      return std::nullopt;
    }
    ADD_FAILURE() << path << " does not compile:\n" << text;
    return std::nullopt;
  }
  return std::move(r.program);
}

class ShaderSuiteTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ShaderSuiteTest, SettingsPointAtExistingFiles) {
  const ShaderSettings s = load_shader_settings(kShaders + GetParam() + ".json");
  EXPECT_EQ(s.name, GetParam());
  EXPECT_TRUE(std::filesystem::exists(s.shader_path)) << s.shader_path;
  if (!s.simplified_path.empty()) {
    EXPECT_TRUE(std::filesystem::exists(s.simplified_path)) << s.simplified_path;
  }
  for (const std::string& t : s.scene.textures) {
    if (!t.empty()) {
      EXPECT_TRUE(std::filesystem::exists(t)) << t;
    }
  }
  EXPECT_FALSE(s.aux.empty());
  EXPECT_EQ(s.reference_spp, 1000);
  EXPECT_FLOAT_EQ(s.reference_sigma, 0.5f);
  EXPECT_FLOAT_EQ(s.input_sigma, 0.3f);
  EXPECT_EQ(settings_path_for_shader(s.shader_path), kShaders + GetParam() + ".json");
  if (!s.simplified_path.empty()) {
    EXPECT_EQ(settings_path_for_shader(s.simplified_path), kShaders + GetParam() + ".json");
  }
}

// Shader and simplified variant: outputs = fragColor + the aux list, with RGB + aux
// components = the RGBx width; the per-pixel inputs match the geometry.
TEST_P(ShaderSuiteTest, CompilesWithTheRgbxOutputs) {
  const ShaderSettings s = load_shader_settings(kShaders + GetParam() + ".json");
  std::vector<std::string> files = {s.shader_path};
  if (!s.simplified_path.empty()) files.push_back(s.simplified_path);
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    std::string skip;
    const std::optional<Program> p = compile_or_skip(file, &skip);
    if (!skip.empty()) GTEST_SKIP() << skip;
    ASSERT_TRUE(p.has_value());
    ASSERT_EQ(p->outputs.size(), 1 + s.aux.size());
    EXPECT_EQ(p->outputs[0].components.size(), 4u);
    int channels = 3;
    for (const std::string& name : s.aux) {
      const Output* out = p->find_output(name);
      ASSERT_NE(out, nullptr) << "aux output " << name;
      channels += int(out->components.size());
    }
    EXPECT_EQ(channels, s.rgbx_channels);
    std::set<std::string> per_pixel;
    for (const InputSlot& in : p->inputs)
      if (in.kind == InputKind::PerPixel) per_pixel.insert(in.name);
    if (s.scene.geometry.kind == GeometryKind::Plane) {
      EXPECT_TRUE(per_pixel.count("hitPosition") && per_pixel.count("hitMask"));
      EXPECT_FALSE(per_pixel.count("rayOrigin"));
    } else {
      EXPECT_TRUE(per_pixel.count("rayOrigin") && per_pixel.count("rayDir"));
      EXPECT_FALSE(per_pixel.count("hitMask"));
    }
  }
}

// A small render of a test-set view through the real renderer: finite, neither black nor
// flat, with as many aux planes as the settings' RGBx width says.
TEST_P(ShaderSuiteTest, RendersASmallFrame) {
  const ShaderSettings s = load_shader_settings(kShaders + GetParam() + ".json");
  std::string skip;
  const std::optional<Program> p = compile_or_skip(s.shader_path, &skip);
  if (!skip.empty()) GTEST_SKIP() << skip;
  ASSERT_TRUE(p.has_value());
  const Renderer renderer(*p, s.scene);
  RenderRequest request;
  request.image_width = request.width = 48;  // same view as 960x640: rays scale with the image
  request.image_height = request.height = 32;
  const CameraSample view = sample_cameras(s.camera, "test_similar", 1, 1).at(0);
  request.camera = view.camera;
  request.time = view.time;
  request.sigma = s.input_sigma;
  request.trace = false;
  request.threads = 1;
  const Frame f = renderer.render(request);
  EXPECT_EQ(int(f.aux_names.size()) + 3, s.rgbx_channels);
  const size_t n = size_t(f.width) * f.height;
  size_t finite = 0;
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < 3 * n; ++i)
    if (std::isfinite(f.color[i])) {
      ++finite;
      sum += f.color[i];
      sum2 += double(f.color[i]) * f.color[i];
    }
  EXPECT_EQ(finite, 3 * n);
  const double mean = sum / double(finite), var = sum2 / double(finite) - mean * mean;
  EXPECT_GT(var, 1e-4) << "a flat image";
  EXPECT_GT(mean, 0.02) << "a black image";
}

INSTANTIATE_TEST_SUITE_P(Suite, ShaderSuiteTest, ::testing::ValuesIn(kSuite));

// The reference's loop flags (docs/REPRODUCTION.md §5): which unrolled loops of which length
// are iterative.
struct LoopExpectation {
  const char* file;
  int iterations;
  LoopClassOverride override_class;
  int min_count;  // loops of that length and class, at least
};

TEST(ShaderSuiteLoopsTest, LoopsCarryTheReferenceTraceClasses) {
  const LoopExpectation expectations[] = {
      {"mandelbrot.glsl", 20, LoopClassOverride::Plain, 1},
      {"mandelbrot_simplified.glsl", 10, LoopClassOverride::Plain, 1},
      {"trippy_heart.glsl", 100, LoopClassOverride::Plain, 1},
      {"trippy_heart_simplified.glsl", 50, LoopClassOverride::Plain, 1},
      {"mandelbulb.glsl", 48, LoopClassOverride::Iterative, 1},
      {"mandelbulb_simplified.glsl", 48, LoopClassOverride::Iterative, 1},
      {"gear.glsl", 128, LoopClassOverride::Iterative, 1},
      {"gear.glsl", 16, LoopClassOverride::Iterative, 2},  // soft shadow, called twice
      {"gear.glsl", 5, LoopClassOverride::Iterative, 1},   // ambient occlusion
      {"oceanic.glsl", 20, LoopClassOverride::Iterative, 1},
      {"oceanic.glsl", 7, LoopClassOverride::Iterative, 1},
      {"oceanic.glsl", 10, LoopClassOverride::Iterative, 1},
      {"venice.glsl", 140, LoopClassOverride::Iterative, 1},
      {"venice.glsl", 50, LoopClassOverride::Iterative, 1},
      {"venice_simplified.glsl", 100, LoopClassOverride::Iterative, 1},
      {"venice_simplified.glsl", 20, LoopClassOverride::Iterative, 1},
  };
  for (const LoopExpectation& e : expectations) {
    SCOPED_TRACE(std::string(e.file) + " loop of " + std::to_string(e.iterations));
    std::string skip;
    const std::optional<Program> p = compile_or_skip(kShaders + e.file, &skip);
    if (!skip.empty()) GTEST_SKIP() << skip;
    ASSERT_TRUE(p.has_value());
    int count = 0;
    for (const LoopInfo& loop : p->loops) count += loop.iterations == e.iterations && loop.override_class == e.override_class;
    EXPECT_GE(count, e.min_count);
  }
}

TEST(ShaderSuiteLoopsTest, SimplifiedVariantsAreSmaller) {
  for (const char* name : {"mandelbrot", "bricks", "trippy_heart", "mandelbulb", "venice"}) {
    SCOPED_TRACE(name);
    std::string skip;
    const auto full = compile_or_skip(kShaders + name + ".glsl", &skip);
    const auto simple = compile_or_skip(kShaders + name + "_simplified.glsl", &skip);
    if (!skip.empty()) GTEST_SKIP() << skip;
    ASSERT_TRUE(full && simple);
    EXPECT_LT(simple->graph.size(), full->graph.size());
  }
}

// Independent of our compiler: Khronos' validator accepts every suite shader as GLSL ES.
TEST(ShaderSuiteGlslangTest, GlslangValidatorAcceptsEveryShader) {
  if (std::system("command -v glslangValidator >/dev/null 2>&1") != 0) GTEST_SKIP() << "glslangValidator not installed";
  const std::string cmd = "bash " + kShaders + "check_glslang.sh > /dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << "run shaders/check_glslang.sh for details";
}

// How many texels of `file` (decoded) differ from `texels`; fails the test on a size mismatch.
size_t texel_mismatches(const std::string& path, const TextureImage& expected) {
  const Image file = read_image(path);
  EXPECT_EQ(file.width, expected.width);
  EXPECT_EQ(file.height, expected.height);
  EXPECT_EQ(file.channels, expected.channels);
  if (file.width != expected.width || file.height != expected.height || file.channels != expected.channels)
    return size_t(-1);
  const size_t n = size_t(expected.width) * expected.height;
  size_t mismatches = 0;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < expected.channels; ++c)
      mismatches += std::lround(file.plane(c)[i] * 255.0f) != expected.texels[i * size_t(expected.channels) + size_t(c)];
  return mismatches;
}

TEST(TextureGenTest, SameTexelsTwiceAndEqualToTheCommittedFiles) {
  for (const TextureRecipe& recipe : suite_texture_recipes()) {
    if (recipe.storage != TextureStorage::Committed) continue;
    SCOPED_TRACE(recipe.file);
    const TextureImage a = recipe.generate();
    const TextureImage b = recipe.generate();
    EXPECT_EQ(a.texels, b.texels);
    // The committed file must hold exactly these texels (its bytes depend on the PNG
    // library's compressor, so compare what it decodes to).
    const std::string path = kShaders + "textures/" + recipe.file;
    EXPECT_EQ(texel_mismatches(path, a), 0u) << "regenerate with: build/apps/texgen --only committed";
    EXPECT_LT(std::filesystem::file_size(path), 200u * 1000u) << "textures are committed, keep them small";
  }
}

// The build wrote the large textures from the same recipes (suite_textures target).
TEST(TextureGenTest, BuiltTexturesHoldTheirRecipesTexels) {
  for (const TextureRecipe& recipe : suite_texture_recipes()) {
    if (recipe.storage != TextureStorage::Built) continue;
    SCOPED_TRACE(recipe.file);
    const std::string path = kShaders + "textures/" + recipe.file;
    ASSERT_TRUE(std::filesystem::exists(path)) << "the build makes it: cmake --build build --target suite_textures";
    if (recipe.file != "brick_normal.png") {
      EXPECT_EQ(texel_mismatches(path, recipe.generate()), 0u);
      continue;
    }
    // The 4096^2 map is too slow to remake here: check texels drawn at random.
    const Image file = read_image(path);
    ASSERT_EQ(file.width, 4096);
    ASSERT_EQ(file.height, 4096);
    ASSERT_EQ(file.channels, 3);
    uint64_t state = 12345;
    for (int k = 0; k < 2000; ++k) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      const int i = int((state >> 20) % 4096), j = int((state >> 40) % 4096);
      const std::array<double, 3> n = brick_normal_at(4096, i, j);
      const size_t at = size_t(4095 - j) * 4096 + size_t(i);  // file row 0 is the top
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(std::lround(file.plane(c)[at] * 255.0f), std::lround(std::clamp(0.5 * (n[size_t(c)] + 1), 0.0, 1.0) * 255.0))
            << "texel " << i << ", " << j << " channel " << c;
    }
  }
}

// venice.glsl addresses its textures in texels of a 1024^2 tile (as the reference's stack);
// bound maps of another size would make its texels larger or smaller than the reference's.
TEST(TextureGenTest, VeniceTexturesAreTheTileSizeItsLookupsAssume) {
  const ShaderSettings s = load_shader_settings(kShaders + "venice.json");
  for (int channel = 0; channel < 3; ++channel) {
    SCOPED_TRACE(s.scene.textures[size_t(channel)]);
    const Image image = read_image(s.scene.textures[size_t(channel)]);
    EXPECT_EQ(image.width, 1024);
    EXPECT_EQ(image.height, 1024);
  }
}

// The reference's brick map is a photographed stone wall at 0.015 world units per texel, whose
// shading aliases at a pixel's footprint; ours must have detail down to the texel too, on
// the bricks' faces and not just at their edges, and still read as bricks and mortar.
TEST(TextureGenTest, BrickNormalMapHasStoneDetailDownToTheTexel) {
  const int size = 4096;
  uint64_t state = 99;
  std::vector<double> neighbour_angles;
  int mortar = 0, steep = 0;
  const int draws = 3000;
  for (int k = 0; k < draws; ++k) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    const int i = int((state >> 20) % size), j = int((state >> 40) % size);
    const std::array<double, 3> n = brick_normal_at(size, i, j), e = brick_normal_at(size, i + 1, j);
    ASSERT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-9);
    ASSERT_GT(n[2], 0.0) << "facing up";
    neighbour_angles.push_back(std::acos(std::min(1.0, n[0] * e[0] + n[1] * e[1] + n[2] * e[2])) * 180 / M_PI);
    steep += n[2] < std::cos(30 * M_PI / 180);
    // Mortar: the 0.5-wide lines on each brick's far sides (bricks.glsl's layout).
    const double u = (i + 0.5) * 60.0 / size - 0.28, v = (j + 0.5) * 60.0 / size - 0.28;
    const double y_abs = v - 5 * std::floor(v / 5), x_abs = u - 15 * std::floor(u / 15);
    const bool even = v - 10 * std::floor(v / 10) < 5;
    const double x_sel = even ? x_abs : std::fmod(x_abs + 7.5, 15.0);
    mortar += y_abs > 4.5 || x_sel > 14.5;
  }
  std::sort(neighbour_angles.begin(), neighbour_angles.end());
  const double median = neighbour_angles[neighbour_angles.size() / 2];
  std::printf("brick map: median angle between neighbouring texels %.2f deg, steeper than 30 deg %.1f%%\n", median,
              100.0 * steep / draws);
  EXPECT_GT(median, 1.0) << "texel-scale detail on most texels";
  EXPECT_LT(median, 20.0) << "not white noise";
  EXPECT_GT(steep, draws / 100) << "chipped edges and rough stone tilt some texels strongly";
  EXPECT_LT(steep, draws / 5);
  EXPECT_NEAR(double(mortar) / draws, 0.5 / 5 + 0.5 / 15 - 0.25 / 75, 0.03) << "the mortar lines' share of the wall";
}

TEST(TextureGenTest, PngRoundTripsThroughOpenImageIO) {
  const TextureImage image = generate_venice_light(16, 4, 9);
  const std::string path = ::testing::TempDir() + "texgen_roundtrip.png";
  write_png(path, image);
  const Image back = read_image(path);
  ASSERT_EQ(back.width, 16);
  ASSERT_EQ(back.height, 16);
  ASSERT_EQ(back.channels, 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c)
        ASSERT_NEAR(back.plane(c)[y * 16 + x], image.texels[(size_t(y) * 16 + x) * 3 + c] / 255.0f, 1e-6f);
  std::remove(path.c_str());
}

TEST(TextureGenTest, PermutationTableHoldsEachValueOnce) {
  std::vector<int> seen(256, 0);
  for (int v : perlin_permutation()) ++seen[size_t(v)];
  EXPECT_EQ(perlin_permutation().size(), 256u);
  for (int i = 0; i < 256; ++i) EXPECT_EQ(seen[size_t(i)], 1) << i;
}

// The whole-map generator (heights once, then differences) stores brick_normal_at's normals,
// wrapping at the tile's edges.
TEST(TextureGenTest, BrickMapStoresThePointwiseNormals) {
  const int size = 96;
  const TextureImage map = generate_brick_normal_map(size);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const std::array<double, 3> n = brick_normal_at(size, i, j);
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(map.texels[(size_t(size - 1 - j) * size + size_t(i)) * 3 + size_t(c)],
                  std::lround(std::clamp(0.5 * (n[size_t(c)] + 1), 0.0, 1.0) * 255.0))
            << i << ", " << j;
    }
}

// bricks.glsl's permute(i) = floor(textureLod(perm, ((i + 0.5) / 256, 0.5), 0) * 255 + 0.5)
// relies on bilinear filtering being exact at texel centres, with repeat wrap for i >= 256.
TEST(TextureGenTest, PermutationFetchIsExactThroughTheSampler) {
  const Texture perm = Texture::load(kShaders + "textures/perm256.png");
  for (int i = 0; i < 512; ++i) {
    const float u = (float(i) + 0.5f) / 256.0f;
    const float v = perm.sample(0, u, 0.5f, 0.0f);
    ASSERT_EQ(std::floor(v * 255.0f + 0.5f), float(perlin_permutation()[size_t(i % 256)])) << i;
  }
}

// ---- settings errors ----

std::string settings_error(const std::string& text) {
  try {
    parse_shader_settings(text, "shaders/bad.json");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

std::string valid_settings() { return read_file(kShaders + "gear.json"); }

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const size_t pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

TEST(ShaderSettingsTest, ErrorsNameTheFileAndTheKey) {
  EXPECT_EQ(settings_error(valid_settings()), "(no error)");
  EXPECT_EQ(settings_error("{ \"shader\": ").rfind("shaders/bad.json: invalid JSON: parse error at line 1, column 13", 0), 0u)
      << settings_error("{ \"shader\": ");
  EXPECT_EQ(settings_error("[]"), "shaders/bad.json: the top level: expected an object");
  EXPECT_EQ(settings_error(replace(valid_settings(), "\"shader\"", "\"shadr\"")), "shaders/bad.json: shadr: unknown key");
  EXPECT_EQ(settings_error(replace(valid_settings(), "\"max\": 1", "\"max\": \"1\"")),
            "shaders/bad.json: time.max: expected a number");
  EXPECT_EQ(settings_error(replace(valid_settings(), "\"test_farther\"", "\"test_far\"")),
            "shaders/bad.json: camera.test_far: unknown key");
  EXPECT_EQ(settings_error(replace(valid_settings(), "\"mode\": \"gear\"", "\"mode\": \"orbit\"")),
            "shaders/bad.json: camera.mode: unknown camera mode 'orbit' (expected plane_random, trippy_topdown, "
            "mandelbulb_box, gear, oceanic or venice_canal)");
  EXPECT_EQ(settings_error(replace(valid_settings(), "\"x\": [-1.5, -1]", "\"x\": [-1, -1.5]")),
            "shaders/bad.json: camera.test_closer.x: expected min <= max");
  EXPECT_EQ(settings_error(replace(valid_settings(), "\"x\": [-1.5, -1]", "\"x\": -1")),
            "shaders/bad.json: camera.test_closer.x: expected [min, max] numbers");
  EXPECT_EQ(settings_error(replace(valid_settings(), "\"type\": \"none\"", "\"type\": \"torus\"")),
            "shaders/bad.json: geometry.type: unknown geometry 'torus' (expected none, plane, sphere or mesh)");
  EXPECT_EQ(settings_error(replace(valid_settings(), "\"rgbx_channels\": 9,", "")),
            "shaders/bad.json: rgbx_channels: expected an integer >= 3 (RGB + aux components)");
  // A split missing altogether.
  std::string no_split = valid_settings();
  const size_t a = no_split.find("\"validation\"");
  no_split.erase(a, no_split.find('\n', a) - a + 1);
  EXPECT_EQ(settings_error(no_split), "shaders/bad.json: camera.validation: missing");
  EXPECT_EQ([] {
    try {
      load_shader_settings("shaders/does_not_exist.json");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  }(),
            "shaders/does_not_exist.json: cannot open shader settings");
}

TEST(ShaderSettingsTest, PathsResolveRelativeToTheSettingsFile) {
  const ShaderSettings s = parse_shader_settings(read_file(kShaders + "venice.json"), "/x/y/venice.json");
  EXPECT_EQ(s.shader_path, "/x/y/venice.glsl");
  EXPECT_EQ(s.simplified_path, "/x/y/venice_simplified.glsl");
  EXPECT_EQ(s.scene.textures[0], "/x/y/textures/venice_noise.png");
  EXPECT_EQ(s.scene.textures[3], "");
  EXPECT_EQ(s.scene.geometry.kind, GeometryKind::None);
  EXPECT_EQ(s.camera.mode, CameraMode::VeniceCanal);
  EXPECT_FLOAT_EQ(s.camera.time.max, 1000.0f);
}

}  // namespace
}  // namespace st
