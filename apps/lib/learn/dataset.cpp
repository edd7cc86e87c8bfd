#include "apps/lib/learn/dataset.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>

#include "apps/lib/hashing.h"
#include "apps/lib/image/saliency.h"
#include "apps/lib/learn/tile_selection.h"
#include "apps/lib/progress.h"

namespace st {

uint64_t derive_seed(uint64_t seed, const std::string& purpose, uint64_t a, uint64_t b, uint64_t c) {
  return Fnv1a()
      .add(std::to_string(seed) + "/" + purpose + "/" + std::to_string(a) + "/" + std::to_string(b) + "/" +
           std::to_string(c))
      .value();
}

namespace {

// Every rank scored its own images and left the others' scores zero: the sum over ranks is
// every score, exactly, on every rank.
void gather_scores(const Ranks& ranks, std::vector<TileScores>& scores) {
  if (ranks.size() == 1) return;
  constexpr size_t kFields = 5;
  std::vector<double> flat(scores.size() * kFields);
  for (size_t i = 0; i < scores.size(); ++i) {
    const TileScores& s = scores[i];
    const double fields[kFields] = {s.saliency, s.laplacian[0], s.laplacian[1], s.laplacian[2], s.colour_variance};
    std::copy_n(fields, kFields, flat.data() + i * kFields);
  }
  ranks.sum(flat);
  for (size_t i = 0; i < scores.size(); ++i) {
    const double* f = flat.data() + i * kFields;
    scores[i] = {f[0], {f[1], f[2], f[3]}, f[4]};
  }
}

std::vector<TileSpec> select_split(const DenoiseScene& scene, const DenoiseConfig& config, const std::string& split,
                                   int images, int budget, int threads, std::ostream* log, const Ranks& ranks) {
  const std::vector<CameraSample> views = scene.views(split, images, config.data_seed);
  const int T = config.tile_size;
  const int columns = scene.settings.image_width / T, rows = scene.settings.image_height / T;
  if (columns < 1 || rows < 1)
    throw std::invalid_argument("tile size " + std::to_string(T) + " exceeds the " + std::to_string(scene.settings.image_width) +
                                "x" + std::to_string(scene.settings.image_height) + " image");
  std::vector<TileSpec> candidates;
  std::vector<TileScores> scores;
  const size_t per_image = size_t(columns) * size_t(rows);
  for (size_t i = 0; i < views.size(); ++i) {
    for (int ty = 0; ty < rows; ++ty)
      for (int tx = 0; tx < columns; ++tx) candidates.push_back({views[i], tx * T, ty * T});
    scores.resize(candidates.size());
    if (!ranks.owns(i)) continue;  // another rank scores this image
    RenderRequest r = scene.request(views[i], threads);
    r.sigma = scene.settings.reference_sigma;  // the reference scores 1-spp renders at sigma 0.5
    r.seed = derive_seed(config.data_seed, "candidate/" + split, i);
    r.trace = false;
    r.jitter_channels = false;
    const Frame frame = scene.reference_renderer().render(r);  // tiles where the target has detail
    const RgbView image{frame.color, frame.width, frame.height};
    const SaliencyMap saliency = spectral_residual_saliency(image);
    for (int ty = 0; ty < rows; ++ty)
      for (int tx = 0; tx < columns; ++tx)
        scores[i * per_image + size_t(ty) * columns + tx] = score_tile(image, saliency, tx * T, ty * T, T);
    progress(log, "  " + split + " candidates: image " + std::to_string(i + 1) + "/" + std::to_string(views.size()),
             i + size_t(ranks.size()) >= views.size());
  }
  gather_scores(ranks, scores);
  const std::vector<size_t> picked =
      select_tiles(scores, {budget, 0.05, derive_seed(config.data_seed, "select/" + split), config.uniform_tile_fraction});
  std::vector<TileSpec> tiles;
  for (size_t i : picked) tiles.push_back(candidates[i]);
  if (tiles.empty()) throw std::runtime_error("no " + split + " tile has any detail: the shader renders nothing");
  return tiles;
}

nlohmann::json view_json(const TileSpec& t) {
  const Camera& c = t.view.camera;
  return {{"position", {c.position.x, c.position.y, c.position.z}},
          {"angles", {c.angles.x, c.angles.y, c.angles.z}},
          {"fov_mode", int(c.fov_mode)},
          {"fov_degrees", c.fov_degrees},
          {"time", t.view.time},
          {"x0", t.x0},
          {"y0", t.y0}};
}

TileSpec view_from_json(const nlohmann::json& j) {
  TileSpec t;
  Camera& c = t.view.camera;
  c.position = {j.at("position")[0].get<float>(), j.at("position")[1].get<float>(), j.at("position")[2].get<float>()};
  c.angles = {j.at("angles")[0].get<float>(), j.at("angles")[1].get<float>(), j.at("angles")[2].get<float>()};
  c.fov_mode = FovMode(j.at("fov_mode").get<int>());
  c.fov_degrees = j.at("fov_degrees");
  t.view.time = j.at("time");
  t.x0 = j.at("x0");
  t.y0 = j.at("y0");
  return t;
}

}  // namespace

TileSet select_dataset_tiles(const DenoiseScene& scene, const DenoiseConfig& config, int threads, std::ostream* log,
                             const Ranks& ranks) {
  TileSet set;
  set.train = select_split(scene, config, "train", config.train_images, config.train_tiles, threads, log, ranks);
  set.validation =
      select_split(scene, config, "validation", config.validation_images, config.validation_tiles, threads, log, ranks);
  return set;
}

nlohmann::json tiles_to_json(const TileSet& tiles) {
  nlohmann::json j{{"train", nlohmann::json::array()}, {"validation", nlohmann::json::array()}};
  for (const TileSpec& t : tiles.train) j["train"].push_back(view_json(t));
  for (const TileSpec& t : tiles.validation) j["validation"].push_back(view_json(t));
  return j;
}

TileSet tiles_from_json(const nlohmann::json& j) {
  TileSet set;
  for (const auto& t : j.at("train")) set.train.push_back(view_from_json(t));
  for (const auto& t : j.at("validation")) set.validation.push_back(view_from_json(t));
  return set;
}

DenoiseDataset::DenoiseDataset(const DenoiseScene& scene, const DenoiseConfig& config, TileSet tiles,
                               std::string cache_dir, int threads)
    : scene_(scene),
      config_(config),
      task_(task_named(config.task)),
      tiles_(std::move(tiles)),
      cache_(std::move(cache_dir)),
      threads_(threads),
      spp_(config.reference_spp > 0 ? config.reference_spp : scene.settings.reference_spp) {
  // No condition until prepare_references makes the task's: a task without conditions can
  // render inputs (a benchmark, the whitening statistics) without references.
  train_conditions_.assign(tiles_.train.size(), {});
  validation_conditions_.assign(tiles_.validation.size(), {});
}

ReferenceKey DenoiseDataset::key(const TileSpec& tile, bool validation, size_t index) const {
  ReferenceKey k;
  k.scene_hash = scene_.target_hash;
  k.camera = tile.view.camera;
  k.time = tile.view.time;
  k.image_width = scene_.settings.image_width;
  k.image_height = scene_.settings.image_height;
  k.x0 = tile.x0;
  k.y0 = tile.y0;
  k.width = k.height = config_.tile_size;
  k.spp = spp_;
  k.sigma = scene_.settings.reference_sigma;
  k.seed = derive_seed(config_.data_seed, validation ? "reference/validation" : "reference/train", index);
  return k;
}

void DenoiseDataset::prepare_references(std::ostream* log, const Ranks& ranks) {
  if (ranks.size() > 1) {  // each rank renders its share of the missing references into the cache
    for (int pass = 0; pass < 2; ++pass) {
      const bool validation = pass == 1;
      const auto& list = validation ? tiles_.validation : tiles_.train;
      for (size_t i = 0; i < list.size(); ++i) {
        if (!ranks.owns(i)) continue;
        bool rendered = false;
        cache_.get(key(list[i], validation, i), scene_.reference_renderer(), threads_, &rendered);
        progress(log,
                 std::string("  ") + (validation ? "validation" : "train") + " references of rank 0: tile " +
                     std::to_string(i + 1) + "/" + std::to_string(list.size()),
                 i + ranks.size() >= list.size());
      }
    }
    ranks.barrier();
  }
  for (int pass = 0; pass < 2; ++pass) {
    const bool validation = pass == 1;
    const auto& list = validation ? tiles_.validation : tiles_.train;
    auto& refs = validation ? validation_refs_ : train_refs_;
    refs.clear();
    size_t rendered_count = 0;
    for (size_t i = 0; i < list.size(); ++i) {
      bool rendered = false;
      refs.push_back(cache_.get(key(list[i], validation, i), scene_.reference_renderer(), threads_, &rendered));
      rendered_count += rendered;
      progress(log,
               std::string("  ") + (validation ? "validation" : "train") + " references: " + std::to_string(i + 1) +
                   "/" + std::to_string(list.size()) + " (" + std::to_string(rendered_count) + " rendered at " +
                   std::to_string(spp_) + " spp, the rest cached)",
               i + 1 == list.size());
    }
    make_targets(validation, log);
  }
}

void DenoiseDataset::make_targets(bool validation, std::ostream* log) {
  const auto& list = validation ? tiles_.validation : tiles_.train;
  auto& refs = validation ? validation_refs_ : train_refs_;
  auto& conditions = validation ? validation_conditions_ : train_conditions_;
  conditions.assign(list.size(), {});
  if (task_.target == Task::Target::Reference && task_.conditions.empty()) return;
  const int T = config_.tile_size, m = config_.margin;
  for (size_t i = 0; i < list.size(); ++i) {
    RenderRequest r = scene_.request(list[i].view, threads_);
    r.x0 = list[i].x0 - m, r.y0 = list[i].y0 - m;
    r.width = r.height = T + 2 * m;
    r.seed = derive_seed(config_.data_seed, validation ? "condition/validation" : "condition/train", i);
    conditions[i] = task_condition(task_, scene_, r);
    refs[i] = task_target(task_, std::move(refs[i]), T, T, conditions[i].cropped(m));
    progress(log,
             std::string("  ") + (validation ? "validation" : "train") + " targets (" + task_.name +
                 "): " + std::to_string(i + 1) + "/" + std::to_string(list.size()),
             i + 1 == list.size());
  }
}

const std::vector<float>& DenoiseDataset::reference(bool validation, size_t index) const {
  return (validation ? validation_refs_ : train_refs_).at(index);
}

void DenoiseDataset::render_input(bool validation, size_t index, uint64_t seed, bool with_trace, Frame& frame) const {
  const TileSpec& tile = (validation ? tiles_.validation : tiles_.train).at(index);
  RenderRequest r = scene_.request(tile.view, threads_);
  r.x0 = tile.x0 - config_.margin;
  r.y0 = tile.y0 - config_.margin;
  r.width = r.height = config_.tile_size + 2 * config_.margin;
  r.sigma = scene_.settings.input_sigma;
  r.seed = seed;
  r.trace = with_trace;
  r.jitter_channels = with_trace;
  scene_.renderer->render_into(r, frame);
  append_condition_planes(task_, (validation ? validation_conditions_ : train_conditions_).at(index), frame);
}

void DenoiseDataset::render_statistics_frame(size_t index, uint64_t seed, Frame& frame) const {
  const TileSpec& tile = tiles_.train.at(index);
  RenderRequest r = scene_.request(tile.view, threads_);
  r.x0 = tile.x0;
  r.y0 = tile.y0;
  r.width = r.height = config_.tile_size;
  r.sigma = scene_.settings.reference_sigma;
  r.seed = seed;
  r.trace = true;
  r.jitter_channels = true;
  scene_.renderer->render_into(r, frame);
  append_condition_planes(task_, train_conditions_.at(index).cropped(config_.margin), frame);
}

}  // namespace st
