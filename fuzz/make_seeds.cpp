// Writes the seed inputs that only the project's own writers can make (checkpoints,
// whitening statistics, shadetrace EXRs, small PNGs) into OUT/<harness>/, in each
// harness's input layout (a switch byte first where the harness has one). scripts/fuzz.sh
// adds the repository's shaders, settings and fixtures beside them.
//
// Usage: fuzz_make_seeds OUT
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/seed_net.h"
#include "nn/adam.h"
#include "nn/checkpoint.h"
#include "runtime/exr_io.h"
#include "runtime/image_io.h"
#include "runtime/whitening.h"

namespace fs = std::filesystem;

namespace {

std::vector<uint8_t> read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The file at `from`, prefixed by each switch byte, as OUT/<harness>/<name>-<switch>.
void add_seed(const fs::path& out, const std::string& harness, const std::string& name, const fs::path& from,
              std::vector<int> switches) {
  const std::vector<uint8_t> bytes = read_all(from);
  fs::create_directories(out / harness);
  for (int s : switches) {
    std::ofstream o(out / harness / (name + (s < 0 ? "" : "-" + std::to_string(s))), std::ios::binary);
    if (s >= 0) o.put(char(s));
    o.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  }
  fs::remove(from);
}

void checkpoints(const fs::path& out, const fs::path& tmp) {
  st::fuzz::SeedNet net;
  st::Adam adam(net.parameters());
  const st::CheckpointMetadata meta = {{"shader_hash", "0123456789abcdef"}, {"epoch", "3"}, {"features", "trace"}};
  st::save_checkpoint((tmp / "a.ckpt").string(), net, &adam, meta);
  add_seed(out, "checkpoint", "with_optimizer", tmp / "a.ckpt", {0, 1});
  st::save_checkpoint((tmp / "b.ckpt").string(), net, nullptr, {});
  add_seed(out, "checkpoint", "no_optimizer", tmp / "b.ckpt", {0, 1});
}

void whitening(const fs::path& out, const fs::path& tmp) {
  // Channels of each kind the format distinguishes: spread, discrete, constant, non-finite.
  std::vector<float> spread, discrete, constant, nonfinite;
  for (int i = 0; i < 64; ++i) {
    spread.push_back(float(i * i) * 0.37f - 3.0f);
    discrete.push_back(float(i % 3));
    constant.push_back(2.5f);
    nonfinite.push_back(i % 2 ? 1.0f / 0.0f : 0.0f / 0.0f);
  }
  const std::vector<const float*> planes = {spread.data(), discrete.data(), constant.data(), nonfinite.data()};
  st::WhiteningOptions released;
  released.clip_to_observed = true;
  released.nan_to_zero = true;
  int k = 0;
  for (const st::WhiteningOptions& o : {st::WhiteningOptions{}, released}) {
    st::WhiteningStats s = st::compute_whitening(planes, spread.size(), o);
    s.tag = "fuzz seed " + std::to_string(k);
    const fs::path p = tmp / "w.txt";
    s.save(p.string());
    add_seed(out, "whitening", "stats" + std::to_string(k++), p, {0, 1});
  }
}

void exrs(const fs::path& out, const fs::path& tmp) {
  st::Frame f;
  f.width = 4, f.height = 3;
  const size_t n = size_t(f.width) * f.height;
  for (size_t i = 0; i < 3 * n; ++i) f.color.push_back(float(i) / float(3 * n));
  f.aux_names = {"normal.x", "normal.y", "normal.z", "depth"};
  for (size_t i = 0; i < 4 * n; ++i) f.aux.push_back(float(i % 7) - 3.0f);
  for (size_t i = 0; i < 2 * n; ++i) f.trace.push_back(i % 5 == 0 ? 1e30f : float(i));
  for (size_t i = 0; i < 2 * n; ++i) f.jitter.push_back(float(i % 4) / 4.0f);
  std::vector<st::TraceChannel> manifest(2);
  manifest[0] = {0, 7, "fuzz.glsl:3:9", "col.x", "Mul", -1, 0, ""};
  manifest[1] = {1, 9, "fuzz.glsl:5:13", "z.y", "Add", 0, 2, "iterative"};
  const fs::path p = tmp / "f.exr";
  st::write_exr(p.string(), f, manifest, false, {{"shadetrace.seed", "full"}});
  add_seed(out, "exr", "full_float.exr", p, {-1});
  st::write_exr(p.string(), f, manifest, true);
  add_seed(out, "exr", "full_half.exr", p, {-1});
  st::Frame plain;
  plain.width = 2, plain.height = 2;
  plain.color.assign(12, 0.25f);
  st::write_exr(p.string(), plain, {}, false);
  add_seed(out, "exr", "colour_only.exr", p, {-1});
}

void pngs(const fs::path& out, const fs::path& tmp) {
  for (int channels = 1; channels <= 4; ++channels) {
    std::vector<uint8_t> pixels;
    for (int i = 0; i < 5 * 3 * channels; ++i) pixels.push_back(uint8_t(i * 37));
    const fs::path p = tmp / "t.png";
    st::write_image_u8(p.string(), pixels.data(), 5, 3, channels, channels >= 3 ? "sRGB" : nullptr);
    add_seed(out, "texture", "tiny" + std::to_string(channels) + ".png", p, {0, 1, 3});
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path tmp = out / ".tmp";
  fs::create_directories(tmp);
  try {
    checkpoints(out, tmp);
    whitening(out, tmp);
    exrs(out, tmp);
    pngs(out, tmp);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_seeds: %s\n", e.what());
    return 1;
  }
  fs::remove_all(tmp);
  return 0;
}
