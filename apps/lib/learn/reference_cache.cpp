#include "apps/lib/learn/reference_cache.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "apps/lib/hashing.h"
#include "apps/lib/render_request.h"
#include "runtime/exr_io.h"

namespace st {
namespace {

constexpr const char* kKeyAttribute = "shadetrace.reference_key";

std::string f(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", double(v));
  return buf;
}

std::vector<float> clipped(std::vector<float> planes) {
  for (float& v : planes) v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
  return planes;
}

}  // namespace

std::string reference_key_text(const ReferenceKey& k) {
  const Camera& c = k.camera;
  return "scene=" + k.scene_hash + " cam=" + f(c.position.x) + "," + f(c.position.y) + "," + f(c.position.z) + "," +
         f(c.angles.x) + "," + f(c.angles.y) + "," + f(c.angles.z) + " fov=" + std::to_string(int(c.fov_mode)) + ":" +
         f(c.fov_degrees) + " time=" + f(k.time) + " image=" + std::to_string(k.image_width) + "x" +
         std::to_string(k.image_height) + " window=" + std::to_string(k.x0) + "," + std::to_string(k.y0) + "," +
         std::to_string(k.width) + "x" + std::to_string(k.height) + " spp=" + std::to_string(k.spp) +
         " sigma=" + f(k.sigma) + " seed=" + std::to_string(k.seed);
}

ReferenceCache::ReferenceCache(std::string directory) : directory_(std::move(directory)) {}

std::string ReferenceCache::path_for(const ReferenceKey& key) const {
  return directory_ + "/" + Fnv1a().add(reference_key_text(key)).hex() + ".exr";
}

bool ReferenceCache::contains(const ReferenceKey& key) const {
  const std::string path = path_for(key);
  if (!std::filesystem::exists(path)) return false;
  try {
    std::map<std::string, std::string> attributes;
    const Frame frame = read_exr(path, nullptr, &attributes);
    return attributes[kKeyAttribute] == reference_key_text(key) && frame.width == key.width &&
           frame.height == key.height;
  } catch (const std::exception&) {
    return false;
  }
}

Frame ReferenceCache::render(const ReferenceKey& key, const Renderer& renderer, int threads) {
  RenderRequest r = view_request(key.image_width, key.image_height, {key.camera, key.time}, threads,
                                 {key.x0, key.y0, key.width, key.height});
  r.spp = key.spp;
  r.sigma = key.sigma;
  r.seed = key.seed;
  r.trace = false;
  r.jitter_channels = false;
  return renderer.render(r);
}

std::vector<float> ReferenceCache::get(const ReferenceKey& key, const Renderer& renderer, int threads,
                                       bool* rendered) {
  const std::string path = path_for(key);
  if (rendered) *rendered = false;
  if (std::filesystem::exists(path)) {
    try {
      std::map<std::string, std::string> attributes;
      Frame frame = read_exr(path, nullptr, &attributes);
      if (attributes[kKeyAttribute] == reference_key_text(key) && frame.width == key.width &&
          frame.height == key.height)
        return clipped(std::move(frame.color));
    } catch (const std::exception&) {
      // An unreadable entry is rendered again below and replaced.
    }
  }
  Frame frame = render(key, renderer, threads);
  Frame colour_only;
  colour_only.width = frame.width;
  colour_only.height = frame.height;
  colour_only.color = frame.color;
  std::filesystem::create_directories(directory_);
  write_exr(path, colour_only, {}, false, {{kKeyAttribute, reference_key_text(key)}});
  if (rendered) *rendered = true;
  return clipped(std::move(frame.color));
}

}  // namespace st
