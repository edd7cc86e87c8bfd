#include "apps/lib/learn/training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <random>
#include <sstream>
#include <thread>

#include "apps/lib/atomic_file.h"
#include "apps/lib/hashing.h"
#include "apps/lib/image/plot.h"
#include "apps/lib/learn/adversarial.h"
#include "apps/lib/learn/dataset.h"
#include "apps/lib/learn/denoise_model.h"
#include "apps/lib/learn/model_dir.h"
#include "apps/lib/learn/ranks.h"
#include "apps/lib/learn/shared_training.h"
#include "apps/lib/learn/temporal.h"
#include "apps/lib/learn/temporal_training.h"
#include "apps/lib/progress.h"
#include "nn/adam.h"
#include "nn/checkpoint.h"
#include "nn/loss.h"
#include "nn/parallel.h"

namespace st {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string duration_text(double s) {
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%dh%02dm", int(s / 3600), int(std::fmod(s, 3600) / 60));
  else
    std::snprintf(buf, sizeof buf, "%dm%02ds", int(s / 60), int(std::fmod(s, 60)));
  return buf;
}

// Where an epoch's wall time went.
struct EpochTimes {
  double render = 0, whiten = 0, network = 0, validation = 0, checkpoint = 0;
};

struct EpochRecord {
  int epoch;
  double train_loss, validation_loss, seconds;
  long step = 0;                // Adam steps so far
  double learning_rate = 0;     // at the epoch's last step
  EpochTimes times;
};

std::string history_csv(const std::vector<EpochRecord>& history) {
  std::ostringstream s;
  s << "epoch,train_loss,validation_loss,seconds,step,learning_rate,render_s,whiten_s,network_s,validation_s,"
       "checkpoint_s\n"
    << std::setprecision(9);
  for (const EpochRecord& r : history)
    s << r.epoch << "," << r.train_loss << "," << r.validation_loss << "," << r.seconds << "," << r.step << ","
      << r.learning_rate << "," << r.times.render << "," << r.times.whiten << "," << r.times.network << ","
      << r.times.validation << "," << r.times.checkpoint << "\n";
  return s.str();
}

std::vector<EpochRecord> parse_history(const std::string& csv) {
  std::vector<EpochRecord> out;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    EpochRecord r{};
    EpochTimes& t = r.times;
    // Histories written before the step and timing columns existed have only the first four.
    const int n = std::sscanf(line.c_str(), "%d,%lf,%lf,%lf,%ld,%lf,%lf,%lf,%lf,%lf,%lf", &r.epoch, &r.train_loss,
                              &r.validation_loss, &r.seconds, &r.step, &r.learning_rate, &t.render, &t.whiten,
                              &t.network, &t.validation, &t.checkpoint);
    if (n != 4 && n != 11) throw std::runtime_error("corrupt loss history in the checkpoint");
    out.push_back(r);
  }
  return out;
}

// The stored config must equal the requested one, except for the epoch count (a finished
// run may be extended).
void check_same_run(const nlohmann::json& stored, const nlohmann::json& requested, const std::string& path) {
  for (const auto& [key, value] : requested.items()) {
    if (key == "epochs") continue;
    if (!stored.contains(key) || stored[key] != value)
      throw std::runtime_error(path + ": the directory holds a run made with other arguments (" + key + " was " +
                               (stored.contains(key) ? stored[key].dump() : "absent") + ", now " + value.dump() +
                               "); use another --out or the same arguments");
  }
}

class PortableRng {  // fully specified engine; no std distributions (they differ by library)
 public:
  explicit PortableRng(uint64_t seed) : engine_(seed) {}
  size_t below(size_t n) { return size_t(engine_() % n); }

 private:
  std::mt19937_64 engine_;
};

std::vector<size_t> epoch_order(size_t n, uint64_t seed, int epoch) {
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  PortableRng rng(derive_seed(seed, "order", uint64_t(epoch)));
  for (size_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  return order;
}

void copy_reference(const std::vector<float>& ref, Tensor& target, int b) {
  std::copy(ref.begin(), ref.end(), target.plane(b, 0));
}

// Sharded by tile across ranks (each renders its own tiles and skips the others'); rank 0
// merges the shards into exactly the statistics one process computes and returns them. The
// other ranks return nothing.
std::optional<WhiteningStats> compute_statistics(const DenoiseDataset& data, const FeatureLayout& layout,
                                                 const DenoiseConfig& config, const Ranks& ranks, std::ostream* log) {
  WhiteningAccumulator acc(size_t(layout.size()), denoise_whitening_options(config));
  const auto& tiles = data.tiles().train;
  const int T = config.tile_size;
  Tensor buffer(1, layout.size(), T, T);
  Frame frame;
  for (size_t i = 0; i < tiles.size(); ++i) {
    if (!ranks.owns(i)) {
      acc.skip(buffer.plane_size());
      continue;
    }
    data.render_statistics_frame(i, derive_seed(config.seed, "statistics", i), frame);
    gather_features(frame, layout, buffer, 0);
    std::vector<const float*> planes;
    for (int c = 0; c < layout.size(); ++c) planes.push_back(buffer.plane(0, c));
    acc.add(planes, buffer.plane_size());
    progress(log, "  whitening statistics: tile " + std::to_string(i + 1) + "/" + std::to_string(tiles.size()),
             i + ranks.size() >= tiles.size());
  }
  const std::vector<std::string> shards = ranks.size() > 1 ? ranks.gather_to_root(acc.serialize())
                                                            : std::vector<std::string>{};
  if (!ranks.root()) return std::nullopt;
  for (size_t r = 1; r < shards.size(); ++r) acc.merge(shards[r]);
  WhiteningStats stats = acc.finish();
  fix_colour_channels(stats, layout);
  return stats;
}

}  // namespace

void train_denoiser(const DenoiseConfig& config, const std::string& out_dir, const TrainRunOptions& options) {
  const Ranks& ranks = Ranks::world();
  std::ostream* log = ranks.root() ? options.log : nullptr;  // one voice for the run
  const auto run_start = Clock::now();
  // Ranks on one machine share its cores unless told otherwise.
  const int threads = options.threads > 0 || ranks.size() == 1
                          ? options.threads
                          : std::max(1, int(std::thread::hardware_concurrency()) / ranks.size());
  if (threads > 0) set_nn_threads(threads);
  if (config.temporal_frames > 0 && ranks.size() > 1)
    throw std::runtime_error("a temporal model trains in one process (its batch is a sequence or a few)");
  if (ranks.size() > config.batch)
    throw std::runtime_error(std::to_string(ranks.size()) + " ranks but a batch of " + std::to_string(config.batch) +
                             " tiles: every rank needs at least one tile of each batch");
  fs::create_directories(out_dir);
  const ModelDir dir{out_dir};
  const std::string config_path = dir.config();
  const nlohmann::json requested = to_json(config);
  if (fs::exists(config_path)) {
    nlohmann::json stored;
    try {
      stored = nlohmann::json::parse(read_file(config_path));
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(config_path + ": not a valid run configuration (" + e.what() + ")");
    }
    nlohmann::json stored_config;
    try {
      stored_config = to_json(denoise_config_from_json(stored.at("config")));
    } catch (const std::exception& e) {
      throw std::runtime_error(config_path + ": not a valid run configuration (" + e.what() + ")");
    }
    // A run that failed before its first checkpoint (a tile size too large for the image, a
    // bad learning rate) trained nothing: its corrected rerun replaces it, with the files
    // prepared from the old arguments.
    if (!dir.trained() && stored_config != requested) {
      if (log) *log << out_dir << ": replacing the arguments of a run that never trained\n";
      if (ranks.root())
        for (const std::string& prepared : {dir.tiles(), dir.whitening(), dir.log()}) fs::remove(prepared);
    } else {
      check_same_run(stored_config, requested, config_path);
    }
  }

  if (log) *log << "loading " << config.shader << "\n";
  const DenoiseScene scene = load_task_scene(config.shader, config.task, config.trace_choice());
  const ModelShape shape = model_shape(scene, config);
  if (log)
    *log << "  trace " << scene.program.trace.size() << " channels (full " << scene.full_trace_length
         << ", strategy " << scene.trace_strategy << ", every_nth " << scene.trace_every_nth << "); features " << feature_set_name(config.features) << ": N = " << shape.layout.size()
         << ", K = " << shape.net.first_width << "\n";
  if (fs::exists(config_path) && dir.trained()) {
    // The compiler may have changed since: a model trained on other trace channels cannot resume.
    const nlohmann::json stored = nlohmann::json::parse(read_file(config_path));
    require_same_trace(stored, scene, config, config_path, "train into another --out");
  }
  ranks.barrier();  // every rank has checked the stored configuration before rank 0 replaces it
  if (ranks.root())
    write_file_atomic(config_path, nlohmann::json{{"config", requested},
                                                {"scene_hash", scene.scene_hash},
                                                {"trace_hash", scene.trace_hash},
                                                {"trace", trace_record(scene, config)},
                                                {"input_channels", shape.net.input_channels},
                                                {"first_width", shape.net.first_width},
                                                {"channel_names", shape.layout.names}}
                                     .dump(1) + "\n");

  // A finished run has nothing to do: return before the (possibly long) data preparation.
  // Its last.ckpt (weights and optimiser state, only needed to go on) may have been removed
  // to keep a committed run small: then its log says it finished, and best.ckpt stays.
  const std::string last_path = dir.last(), best_path = dir.best();
  const std::string log_path = dir.log();
  if (fs::exists(last_path)) {
    const CheckpointInfo info = read_checkpoint_info(last_path);
    if (const auto it = info.metadata.find("epoch"); it != info.metadata.end() && std::stoi(it->second) >= config.epochs) {
      if (log) *log << out_dir << ": already trained for " << it->second << " epochs; nothing to do\n";
      return;
    }
  } else if (fs::exists(best_path) && fs::exists(log_path)) {
    const size_t epochs_logged = parse_history(read_file(log_path)).size();
    if (epochs_logged >= size_t(config.epochs)) {
      if (log) *log << out_dir << ": already trained for " << epochs_logged << " epochs (log.csv); nothing to do\n";
      return;
    }
    throw std::runtime_error(out_dir + ": best.ckpt and " + std::to_string(epochs_logged) + " of " +
                             std::to_string(config.epochs) + " epochs in log.csv but no last.ckpt to go on from; "
                             "train into another --out");
  }

  // Tiles: selected once, then read back. Models with the same selection key (other feature
  // sets, training seeds or reference samples) find the selection in the shared cache.
  const std::string cache_dir = options.cache_dir.empty() ? out_dir + "/references" : options.cache_dir;
  const std::string tiles_path = dir.tiles();
  const std::string shared_tiles_path =
      cache_dir + "/tiles-" + Fnv1a().add(scene.scene_hash).add(config.tile_selection_key()).hex() + ".json";
  TileSet tiles;
  auto read_tiles = [](const std::string& path) {
    try {
      return tiles_from_json(nlohmann::json::parse(read_file(path)));
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(path + ": not a valid tile list (" + e.what() + "); remove it to select the tiles again");
    }
  };
  const bool have_tiles = fs::exists(tiles_path), have_shared_tiles = fs::exists(shared_tiles_path);
  ranks.barrier();  // every rank has looked before rank 0 writes either file
  if (have_tiles) {
    tiles = read_tiles(tiles_path);
  } else {
    if (have_shared_tiles) {
      if (log) *log << "tiles from " << shared_tiles_path << "\n";
      tiles = read_tiles(shared_tiles_path);
    } else {
      if (log) *log << "selecting tiles\n";
      tiles = select_dataset_tiles(scene, config, threads, log, ranks);
      if (ranks.root()) {
        fs::create_directories(cache_dir);
        write_file_atomic(shared_tiles_path, tiles_to_json(tiles).dump(1) + "\n");
      }
    }
    if (ranks.root()) write_file_atomic(tiles_path, tiles_to_json(tiles).dump(1) + "\n");
  }
  // A temporal model's tiles are its sequences' first frames; the dataset holds every frame.
  if (config.temporal_frames > 0) tiles = sequence_tiles(tiles, config.temporal_frames);
  DenoiseDataset data(scene, config, tiles, cache_dir, threads);
  data.prepare_references(log, ranks);

  const std::string whitening_path = dir.whitening();
  const std::string tag = whitening_tag(scene, shape.layout);
  WhiteningStats stats;
  if (!ranks.broadcast(fs::exists(whitening_path))) {
    std::optional<WhiteningStats> computed = compute_statistics(data, shape.layout, config, ranks, log);
    if (computed) {
      computed->tag = tag;
      computed->save(whitening_path);
    }
  }
  ranks.barrier();  // rank 0 has the statistics in whitening_path (the file holds exact bits)
  stats = WhiteningStats::load(whitening_path);
  stats.require_compatible(size_t(shape.layout.size()), tag, whitening_path);

  DenoiseNet net(shape.net);
  const int T = config.tile_size, window = T + 2 * config.margin;
  const size_t n_train = tiles.train.size() / size_t(std::max(1, config.temporal_frames));  // tiles or sequences
  const int batch = std::max(1, std::min(config.batch, int(n_train)));
  const int steps_per_epoch = int(n_train / size_t(batch));
  const long total_steps =
      long(steps_per_epoch) * (options.planned_epochs > 0 ? options.planned_epochs : config.epochs);
  scheduled_learning_rate(config, 0, total_steps);  // an unknown schedule fails before any work
  // Steps taken before Adam's own count began: nonzero when its state restarts (shared runs).
  long step_offset = 0;
  AdamOptions adam_options;
  adam_options.learning_rate = config.learning_rate;
  adam_options.schedule = [config, total_steps, &step_offset](int64_t t, double) {
    return scheduled_learning_rate(config, step_offset + long(t) - 1, total_steps);
  };
  Adam adam(net.parameters(), adam_options);
  std::unique_ptr<PerceptualLoss> perceptual;
  if (config.loss == "l2+ssim")
    perceptual = make_perceptual_loss("ssim");
  else if (config.loss != "l2")
    throw std::runtime_error("unknown loss '" + config.loss + "' (expected l2 or l2+ssim)");

  std::unique_ptr<AdversarialTerm> gan;
  std::unique_ptr<TemporalTrainer> temporal;
  if (config.temporal_frames > 0)
    temporal = std::make_unique<TemporalTrainer>(data, config, shape, stats, perceptual.get(), total_steps);
  else if (config.gan_weight > 0)
    gan = std::make_unique<AdversarialTerm>(config, total_steps);

  int start_epoch = 0;
  double best_validation = std::numeric_limits<double>::infinity();
  std::vector<EpochRecord> history;
  if (fs::exists(last_path)) {
    require_own_checkpoint(last_path, scene, config.features);
    const CheckpointMetadata meta = load_checkpoint(last_path, net, &adam);
    start_epoch = std::stoi(meta.at("epoch"));
    best_validation = std::stod(meta.at("best_validation"));
    history = parse_history(meta.at("history"));
    if (gan) {
      const std::string d_path = dir.discriminator(start_epoch);
      if (!fs::exists(d_path))
        throw std::runtime_error(last_path + " is of epoch " + std::to_string(start_epoch) + " but " + d_path +
                                 ", its discriminator, is missing; train into another --out");
      gan->load(d_path);
    }
    if (temporal) temporal->load(dir, start_epoch);
    if (log) *log << "resuming from " << last_path << " after epoch " << start_epoch << "\n";
  }
  if (!options.shared_in.empty()) load_shared_layers(options.shared_in, net);
  if (options.reset_optimizer_moments) {  // a fresh optimiser, as the released shared runs rebuild theirs
    for (auto* moments : {&adam.first_moments(), &adam.second_moments()})
      for (Tensor& m : *moments) m.fill(0.0f);
    adam.set_step_count(0);
    step_offset = long(start_epoch) * steps_per_epoch;
  }
  const auto global_step = [&] { return step_offset + long(adam.step_count()); };

  const bool with_trace = config.features == FeatureSet::Trace;
  long steps_this_process = 0;
  double measured_step_seconds = 0;
  long measured_steps = 0;
  auto last_progress = Clock::now() - std::chrono::seconds(10);
  Frame frame;  // reused by every input render: the trace planes are allocated once
  // This rank's share of every batch: positions b with b mod ranks == rank. Its loss is a
  // mean over its share, so its gradient counts with the weight share / batch.
  std::vector<int> share;
  for (int b = 0; b < batch; ++b)
    if (ranks.owns(size_t(b))) share.push_back(b);
  const double share_weight = double(share.size()) / double(batch);
  const std::vector<Parameter*> parameters = net.parameters();
  std::vector<float> gradients;  // all parameter gradients, one buffer for one reduction

  // The per-frame batch, overwritten by every step (temporal steps render their own frames).
  Tensor input, target;
  if (!temporal) {
    input = Tensor(int(share.size()), shape.layout.size(), window, window);
    target = Tensor(int(share.size()), 3, T, T);
  }
  for (int epoch = start_epoch; epoch < config.epochs; ++epoch) {
    const auto epoch_start = Clock::now();
    const std::vector<size_t> order = epoch_order(n_train, config.seed, epoch);
    double loss_sum = 0, gan_sum = 0, discriminator_sum = 0;
    long discriminator_steps = 0;
    EpochTimes times;
    for (int step = 0; step < steps_per_epoch; ++step) {
      const auto step_start = Clock::now();
      double step_loss = 0;
      if (temporal) {
        // Sequence by sequence, each frame's gradient added as it comes (temporal_training.h).
        const bool learns = temporal->has_discriminators() && global_step() % config.discriminator_interval == 0;
        for (int b = 0; b < batch; ++b) {
          const size_t sequence = order[size_t(step) * batch + b];
          const TemporalTrainer::Losses l = temporal->train_sequence(
              net, sequence, derive_seed(config.seed, "input", epoch, step, b), learns, 1.0 / batch);
          step_loss += l.loss / batch;
          gan_sum += l.gan / batch;
          discriminator_sum += l.discriminator;
          discriminator_steps += l.discriminator_steps;
          times.render += l.render_seconds;
          times.whiten += l.whiten_seconds;
        }
        adam.step();
        adam.zero_grad();
        times.network = seconds_since(epoch_start) - times.render - times.whiten;
      } else {
        for (int s = 0; s < int(share.size()); ++s) {
          const int b = share[size_t(s)];  // the position in the whole batch keys the tile and its noise
          const size_t tile = order[size_t(step) * batch + b];
          const auto render_start = Clock::now();
          data.render_input(false, tile, derive_seed(config.seed, "input", epoch, step, b), with_trace, frame);
          const auto whiten_start = Clock::now();
          times.render += std::chrono::duration<double>(whiten_start - render_start).count();
          fill_whitened(frame, shape.layout, stats, input, s);
          copy_reference(data.reference(false, tile), target, s);
          times.whiten += seconds_since(whiten_start);
        }
        const auto net_start = Clock::now();
        const Tensor prediction = net.forward(input);
        LossResult loss = basic_loss(prediction, target, perceptual.get());
        if (gan) {
          const Tensor condition = AdversarialTerm::condition_of(input, shape.layout.colour_inputs, config.margin);
          gan_sum += gan->add_generator_term(condition, prediction, loss.grad);
          if (gan->learns_at(global_step())) {
            discriminator_sum += gan->step(condition, target, prediction, ranks, share_weight);
            ++discriminator_steps;
          }
        }
        net.backward(loss.grad);
        if (ranks.size() > 1) sum_gradients(ranks, parameters, share_weight, gradients);
        adam.step();
        adam.zero_grad();
        times.network += seconds_since(net_start);
        step_loss = ranks.size() > 1 ? loss.value * share_weight : loss.value;
      }
      loss_sum += step_loss;
      ++steps_this_process;
      measured_step_seconds += seconds_since(step_start);
      ++measured_steps;
      const bool last_step = step + 1 == steps_per_epoch;
      if (log && (last_step || seconds_since(last_progress) >= 2.0)) {
        last_progress = Clock::now();
        const double per_step = measured_step_seconds / double(measured_steps);
        const double remaining = per_step * (double(config.epochs - epoch) * steps_per_epoch - step - 1);
        *log << "epoch " << (epoch + 1) << "/" << config.epochs << " step " << (step + 1) << "/" << steps_per_epoch
             << " (" << global_step() << " total) loss " << std::setprecision(5) << step_loss << " | "
             << std::setprecision(3) << batch / per_step << (temporal ? " sequences/s" : " tiles/s") << " (render "
             << int(100 * (times.render + times.whiten) / (times.render + times.whiten + times.network))
             << "%) | lr " << std::setprecision(3) << adam.current_learning_rate();
        if (gan || (temporal && temporal->has_discriminators()))
          *log << " | GAN term " << std::setprecision(3) << gan_sum / double(step + 1) << ", L_D "
               << discriminator_sum / double(std::max(1L, discriminator_steps));
        *log << " | ETA "
             << duration_text(remaining) << "\n";
      }
      if (options.stop_after_steps >= 0 && steps_this_process >= options.stop_after_steps) {
        if (log) *log << "stopping abruptly after " << steps_this_process << " steps (test hook)" << std::endl;
        std::_Exit(kStoppedExitCode);  // like a kill: no cleanup, nothing flushed to DIR
      }
    }

    // Validation: fixed inputs per tile, so epochs are comparable.
    const auto validation_start = Clock::now();
    double sums[2] = {0, loss_sum};  // validation, train
    double& validation_sum = sums[0];
    const size_t validation_items = temporal ? temporal->sequences(true) : tiles.validation.size();
    for (size_t i = 0; i < validation_items; ++i) {
      if (!ranks.owns(i)) continue;
      if (temporal) {
        validation_sum += temporal->validation_loss(net, i, derive_seed(config.seed, "validation", i));
        continue;
      }
      Tensor input(1, shape.layout.size(), window, window), target(1, 3, T, T);
      data.render_input(true, i, derive_seed(config.seed, "validation", i), with_trace, frame);
      fill_whitened(frame, shape.layout, stats, input, 0);
      copy_reference(data.reference(true, i), target, 0);
      validation_sum += basic_loss(net.infer(input), target, perceptual.get()).value;
    }
    ranks.sum(sums);
    const double validation_loss = validation_sum / double(std::max<size_t>(1, validation_items));
    const double train_loss = sums[1] / std::max(1, steps_per_epoch);
    times.validation = seconds_since(validation_start);
    const auto checkpoint_start = Clock::now();
    history.push_back({epoch + 1, train_loss, validation_loss, seconds_since(epoch_start), global_step(),
                       scheduled_learning_rate(config, global_step() - 1, total_steps), times});
    const bool improved = validation_loss < best_validation;
    if (improved) best_validation = validation_loss;

    CheckpointMetadata meta = checkpoint_identity(scene, config.features);
    meta.insert({{"epoch", std::to_string(epoch + 1)},
                 {"best_validation", std::to_string(best_validation)},
                 {"history", history_csv(history)},
                 {"validation_loss", std::to_string(validation_loss)}});
    if (ranks.root()) {
      if (improved) save_checkpoint(best_path, net, nullptr, meta);
      // The discriminator and the shared layers of this epoch first: last.ckpt never names
      // a state that is not there.
      if (gan) gan->save(dir.discriminator(epoch + 1), meta);
      if (temporal) temporal->save(dir, epoch + 1, meta);
      if (!options.shared_out.empty()) save_shared_layers(options.shared_out, net, meta);
      save_checkpoint(last_path, net, &adam, meta);
      if (gan) fs::remove(dir.discriminator(epoch));
      if (temporal) temporal->remove(dir, epoch);
      LossCurves curves;
      for (const EpochRecord& r : history) {
        curves.train.push_back(r.train_loss);
        curves.validation.push_back(r.validation_loss);
      }
      save_loss_plot(dir.loss_plot(), curves);
    }
    // Known only after the checkpoints are written, so their copy of the history lacks it.
    history.back().times.checkpoint = seconds_since(checkpoint_start);
    history.back().seconds = seconds_since(epoch_start);
    if (ranks.root()) write_file_atomic(log_path, history_csv(history));
    if (log) {
      const EpochTimes& t = history.back().times;
      *log << "epoch " << (epoch + 1) << " done: train " << std::setprecision(5) << train_loss << ", validation "
           << validation_loss << (improved ? " (best)" : "") << ", " << duration_text(history.back().seconds)
           << std::fixed << std::setprecision(1) << " (render " << t.render << " s, whiten " << t.whiten
           << " s, network " << t.network << " s, validation " << t.validation << " s, checkpoint " << t.checkpoint
           << " s)" << std::defaultfloat << "\n";
    }
  }
  if (log) *log << "training finished in " << duration_text(seconds_since(run_start)) << "; best validation loss "
                << best_validation << "\n";
}

}  // namespace st
