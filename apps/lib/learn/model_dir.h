// A model directory: what `train --out DIR` writes and `infer`, `denoise_report` and a
// resumed `train` read. Its file names are spelled here and nowhere else.
#pragma once

#include <filesystem>
#include <string>

namespace st {

struct ModelDir {
  std::string path;

  std::string config() const { return path + "/config.json"; }      // arguments, hashes, channel names
  std::string best() const { return path + "/best.ckpt"; }          // weights of the best validation epoch
  std::string last() const { return path + "/last.ckpt"; }          // weights and optimiser state to go on from
  // The PatchGAN discriminator and its optimiser after `epoch` (train --gan), beside last.ckpt.
  std::string discriminator(int epoch) const { return path + "/discriminator-" + std::to_string(epoch) + ".ckpt"; }
  // A temporal model's temporal PatchGAN (train --temporal-frames with --gan), beside it.
  std::string temporal_discriminator(int epoch) const {
    return path + "/temporal-discriminator-" + std::to_string(epoch) + ".ckpt";
  }
  std::string log() const { return path + "/log.csv"; }             // one row per epoch
  std::string loss_plot() const { return path + "/loss.png"; }
  std::string tiles() const { return path + "/tiles.json"; }        // the training and validation tiles
  std::string whitening() const { return path + "/whitening.txt"; } // input statistics
  std::string tests() const { return path + "/tests"; }             // infer's scores, one CSV per test group

  bool trained() const { return std::filesystem::exists(best()) || std::filesystem::exists(last()); }
  // The weights to run: best.ckpt, or last.ckpt before the first validation wrote one; "" if neither.
  std::string checkpoint_to_run() const {
    return std::filesystem::exists(best()) ? best() : std::filesystem::exists(last()) ? last() : "";
  }
};

}  // namespace st
