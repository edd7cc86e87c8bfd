// The model the checkpoint seeds are written from and the checkpoint harness loads into: a
// few parameters and a buffer of different shapes, so that mutated seeds reach every check
// of load_checkpoint (names, shapes, buffers, optimiser state) while the files stay small.
// Not a DenoiseNet, which would pull all of nn/ (and its build time) into the harness.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "nn/layer.h"

namespace st::fuzz {

class SeedNet final : public Module {
 public:
  SeedNet() {
    for (size_t i = 0; i < weight_.value.size(); ++i) weight_.value.data()[i] = 0.25f * float(i);
  }
  std::string describe() const override { return "FuzzSeedNet(in=3,out=2)"; }
  std::vector<Parameter*> parameters() override { return {&weight_, &bias_}; }
  std::vector<std::pair<std::string, Tensor*>> buffers() override { return {{"norm.running_mean", &mean_}}; }

 private:
  Parameter weight_{"layer1.weight", 2, 3, 1, 1};
  Parameter bias_{"layer1.bias", 1, 2, 1, 1};
  Tensor mean_{1, 2, 1, 1};
};

}  // namespace st::fuzz
