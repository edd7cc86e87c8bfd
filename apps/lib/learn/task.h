// The learning tasks of `train --task` (paper §5.1–§5.3): which shader the input render comes
// from, what the target is made of the references, and which planes the task adds to the
// network's input.
//   denoise:            the shader's 1-spp trace → its reference (§5.1);
//   simplified:         the settings' simplified variant's 1-spp trace (and aux features) →
//                       the full shader's reference (§5.2, with the L2 loss only);
//   blur:               the shader's 1-spp trace → its reference after a depth-dependent
//                       defocus blur; the per-pixel blur size, over its maximum, is one more
//                       input channel that whitening leaves as it is (§5.3);
//   sharpen:            → the reference after local Laplacian sharpening (§5.3);
//   simplified_sharpen: simplified's input, sharpen's target (Table 1, simplified Trippy Heart).
// As the paper's ground truth, a post-processed target is made from the reference quantised
// to 8 bits; a training tile's target is filtered as a tile (its borders are the tile's, as
// the reference implementation filters its tiles).
#pragma once

#include <string>
#include <vector>

#include "runtime/render.h"

namespace st {

struct DenoiseScene;

struct Task {
  enum class Target { Reference, DefocusBlur, Sharpen };
  std::string name;
  bool input_from_simplified = false;
  Target target = Target::Reference;
  // Planes appended to every input frame after the shader's aux planes, in this order, and
  // given to the network unwhitened (denoise_model.h): blur's "blur_size".
  std::vector<std::string> conditions;
};

// Throws std::runtime_error naming the tasks there are.
const Task& task_named(const std::string& name);
// "denoise, simplified, blur, sharpen, simplified_sharpen"
std::string task_names();

// What a view's target and extra input planes depend on besides its reference, over a
// window of the image: for blur, the per-pixel blur sigma (defocus_blur.h) of a 1-spp depth
// render at the reference sigma. Empty for the other tasks.
struct TaskCondition {
  int width = 0, height = 0;
  std::vector<float> blur_sigma;
  // The window `margin` pixels in from every side.
  TaskCondition cropped(int margin) const;
};

// The condition of `request`'s window (its camera, time, window and seed; the input margin
// included when the request is an input's). Throws std::runtime_error for blur on a shader
// without a "depth" aux output.
TaskCondition task_condition(const Task& task, const DenoiseScene& scene, RenderRequest request);

// Appends the task's condition planes (and their names) to frame.aux; the condition's window
// must be the frame's. blur_size is blur_sigma / its maximum (0 where the maximum is 0).
void append_condition_planes(const Task& task, const TaskCondition& condition, Frame& frame);

// The target of a reference (3 planes of width x height, clipped to [0, 1]) whose window is
// the condition's: the reference itself, or its 8-bit quantisation post-processed.
std::vector<float> task_target(const Task& task, std::vector<float> reference, int width, int height,
                               const TaskCondition& condition);

// Local Laplacian pyramid levels for a width x height image: the paper's 7, or fewer when
// a side is not a multiple of 2^6 (small tiles), down to 1.
int sharpen_pyramid_levels(int width, int height);

}  // namespace st
