// infer: runs a trained denoiser on a full image and, given a reference, scores it against
// the 1-spp input and equal-time supersampling (apps/lib/learn/infer_command.h).
//   infer --model runs/m --shader shaders/mandelbrot.glsl --test-set similar --index 0 -o out.exr
//         [--png out.png] [--ref ref.exr | --ref-cache DIR] [--metrics-json m.json]
//         [--baseline rgbx.exr --side-by-side cmp.png]
//   infer --model runs/m --test-set similar --importance scores.txt [--images N] [--ref-cache DIR]
//         (which trace channels matter: apps/lib/learn/importance_command.h)
//   infer --model runs/m --test-set similar --frames 30 -o seq.exr --animation seq.gif [--ref-cache DIR]
//         (a sequence at t0 + i/30: seq_000.exr ..., the last frame's errors, adjacent-frame differences)
#include <CLI/CLI.hpp>

#include "apps/lib/cli.h"
#include "apps/lib/learn/infer_command.h"

int main(int argc, char** argv) {
  CLI::App app{"Denoise a 1-sample render with a trained model and score it."};
  st::InferOptions options;
  st::add_infer_options(app, options);
  if (const auto code = st::parse_command_line(app, argc, argv)) return *code;
  return st::run_command("infer", [&] { return st::run_infer(options); });
}
