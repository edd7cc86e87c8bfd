// The results of a denoising experiment, read back from its run directories and written as
// Markdown tables and learning-curve plots (experiments/denoise/run.sh).
//
// Layout: RUNS/<shader>/<features>-s<seed>/ holds a model (config.json, log.csv) and its
// scores, tests/<group><index>.csv as written by `infer --metrics-csv`.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace st {

// One test image's scores (the infer CSV columns).
struct TestScore {
  std::string group;  // similar | closer | farther
  int index = 0;
  double psnr = 0, ssim = 0, flip = 0, mse = 0;                 // the model's output
  double input_psnr = 0, input_ssim = 0, input_flip = 0, input_mse = 0;
  double ss_psnr = 0, ss_ssim = 0, ss_flip = 0, ss_mse = 0, ss_spp = 0;  // NaN when not measured
  // Apart over the pixels whose ray hits the geometry and those whose ray misses it; NaN
  // when the shader reads no hit field, the CSV predates the columns, or a part is empty.
  double hit_fraction = 0, mse_hit = 0, mse_miss = 0;
  double seconds = 0;  // the model's time: shader with trace, whitening, network (NaN if not recorded)
};

struct EpochRow {
  int epoch = 0;
  long step = 0;
  double train_loss = 0, validation_loss = 0, seconds = 0;
};

struct ModelRun {
  std::string dir, features;  // features: trace | rgbx | rgb
  std::string task = "denoise";  // the run's task (task.h)
  int seed = 0;
  int epochs_planned = 0;
  std::vector<EpochRow> log;
  std::vector<TestScore> tests;
  bool finished() const { return !log.empty() && log.back().epoch >= epochs_planned; }
};

// Every model directory under RUNS/<shader>/ (directories not named <features>-s<seed> are
// skipped). Throws std::runtime_error naming the file on a malformed config, log or CSV.
std::vector<ModelRun> read_shader_runs(const std::string& shader_dir);

// Parses one `infer --metrics-csv` file (header + one row); columns are found by name.
TestScore parse_test_csv(const std::string& text, const std::string& path);

// Validation (solid) and training (thin) loss against step, ours orange, RGBx blue, seed 2
// and later dashed.
void save_learning_curves(const std::vector<ModelRun>& runs, const std::string& png_path);

// The Markdown section of one preset: per shader and seed the means over the test images,
// the MSE and FLIP ratios ours / RGBx, per-group rows, the MSE of both apart where the rays hit
// and miss the geometry, and the mean FLIP ratio over shaders. `shaders` in the order to list
// them; each maps to its runs. With `include_unfinished`, a model scored before its last epoch
// (its best epoch so far) is tabulated too, marked with the epochs it has run. `shared`: the
// runs are one network for all the shaders (paper §6.3), compared with the paper's rows of it.
std::string results_markdown(const std::vector<std::pair<std::string, std::vector<ModelRun>>>& shaders,
                             const std::string& preset, bool include_unfinished = false, bool shared = false);

// An ablation: the released protocol ("base": every item on) against variants that each turn
// one item off. For each variant and seed, the ours/RGBx ratios of test MSE, test ꟻLIP and best
// validation loss without the item and with it, and their means over seeds. A variant that
// trained only ours (the item does not change RGBx's input) is compared with the base's RGBx.
struct AblationVariant {
  std::string item;       // what the variant turns off, for the table
  std::string shader_dir; // RUNS/<shader> of the variant
};
std::string ablation_markdown(const std::string& base_shader_dir, const std::vector<AblationVariant>& variants);

}  // namespace st
