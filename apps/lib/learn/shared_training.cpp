#include "apps/lib/learn/shared_training.h"

#include <filesystem>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/learn/model_dir.h"

namespace st {
namespace {

namespace fs = std::filesystem;

// The first shared layer of DenoiseNet: layers 1–4 are the encoder.
constexpr int kFirstSharedLayer = 5;

// Layers 5–13 of a DenoiseNet, as a module of their own for checkpoints.
class SharedLayers final : public Module {
 public:
  explicit SharedLayers(DenoiseNet& net) {
    for (Parameter* p : net.parameters()) {
      const size_t dot = p->name.find('.');
      if (p->name.rfind("layer", 0) == 0 && std::stoi(p->name.substr(5, dot - 5)) >= kFirstSharedLayer)
        parameters_.push_back(p);
    }
    width_ = net.config().width;
  }
  std::string describe() const override { return "DenoiseNet layers 5-13 (width=" + std::to_string(width_) + ")"; }
  std::vector<Parameter*> parameters() override { return parameters_; }

 private:
  std::vector<Parameter*> parameters_;
  int width_ = 0;
};

std::string shader_name(const DenoiseConfig& config) { return fs::path(config.shader).stem().string(); }

std::string shared_path(const std::string& out_dir, int epoch, size_t position) {
  return out_dir + "/shared-" + std::to_string(epoch) + "-" + std::to_string(position) + ".ckpt";
}

// Epochs a shader's model has finished (its last.ckpt's; a finished model committed without
// it, its log's), 0 before the first.
int finished_epochs(const std::string& model_dir) {
  const ModelDir dir{model_dir};
  if (!fs::exists(dir.last())) {
    if (!fs::exists(dir.best()) || !fs::exists(dir.log())) return 0;
    std::istringstream log(read_file(dir.log()));
    int rows = -1;  // the header
    for (std::string line; std::getline(log, line);) rows += !line.empty();
    return std::max(rows, 0);
  }
  const CheckpointMetadata meta = read_checkpoint_info(dir.last()).metadata;
  const auto it = meta.find("epoch");
  return it == meta.end() ? 0 : std::stoi(it->second);
}

}  // namespace

void save_shared_layers(const std::string& path, DenoiseNet& net, const CheckpointMetadata& metadata) {
  SharedLayers layers(net);
  save_checkpoint(path, layers, nullptr, metadata);
}

void load_shared_layers(const std::string& path, DenoiseNet& net) {
  SharedLayers layers(net);
  load_checkpoint(path, layers);
}

void train_shared(const std::vector<DenoiseConfig>& configs, const std::string& out_dir, const TrainRunOptions& options) {
  if (configs.size() < 2) throw std::invalid_argument("--shared needs at least two shaders");
  std::set<std::string> names;
  for (const DenoiseConfig& c : configs) {
    if (!names.insert(shader_name(c)).second)
      throw std::invalid_argument("--shared: two shaders named '" + shader_name(c) + "'");
    DenoiseConfig same = c;
    same.shader = configs[0].shader;
    if (to_json(same) != to_json(configs[0]))
      throw std::invalid_argument("--shared: the shaders' runs must differ in the shader alone");
  }
  fs::create_directories(out_dir);
  const int epochs = configs[0].epochs;
  const size_t shaders = configs.size();
  for (int epoch = 0; epoch < epochs; ++epoch)
    for (size_t s = 0; s < shaders; ++s) {
      const std::string model_dir = out_dir + "/" + shader_name(configs[s]);
      const int done = finished_epochs(model_dir);
      if (done > epoch) continue;
      if (done < epoch)
        throw std::runtime_error(model_dir + " has finished " + std::to_string(done) + " epochs where epoch " +
                                 std::to_string(epoch + 1) + " of the shared run expects " + std::to_string(epoch) +
                                 "; was it trained on its own?");
      // The shared layers the previous shader left (none before the very first epoch).
      const bool first = epoch == 0 && s == 0;
      const std::string previous =
          first ? "" : s > 0 ? shared_path(out_dir, epoch, s - 1) : shared_path(out_dir, epoch - 1, shaders - 1);
      if (!first && !fs::exists(previous))
        throw std::runtime_error(previous + ", the shared layers " + shader_name(configs[s]) +
                                 " goes on from, is missing; train into another --out");
      if (options.log)
        *options.log << "== shared epoch " << epoch + 1 << "/" << epochs << ": " << shader_name(configs[s]) << "\n";
      DenoiseConfig config = configs[s];
      config.epochs = epoch + 1;
      TrainRunOptions o = options;
      o.shared_in = previous;
      o.shared_out = shared_path(out_dir, epoch, s);
      o.reset_optimizer_moments = true;
      o.planned_epochs = epochs;
      if (!options.cache_dir.empty()) o.cache_dir = options.cache_dir + "/" + shader_name(configs[s]) + "/references";
      train_denoiser(config, model_dir, o);
      // Keep the shared layers just written and those they came from; older ones are spent.
      for (const auto& e : fs::directory_iterator(out_dir)) {
        const std::string p = e.path().string();
        if (e.path().filename().string().rfind("shared-", 0) == 0 && p != o.shared_out && p != previous)
          fs::remove(e.path());
      }
    }
}

}  // namespace st
