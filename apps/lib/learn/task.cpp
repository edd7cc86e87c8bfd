#include "apps/lib/learn/task.h"

#include <algorithm>
#include <stdexcept>

#include "apps/lib/image/defocus_blur.h"
#include "apps/lib/image/local_laplacian.h"
#include "apps/lib/image/metrics.h"
#include "apps/lib/learn/shader_setup.h"

namespace st {
namespace {

const std::vector<Task>& tasks() {
  static const std::vector<Task> all = {
      {"denoise", false, Task::Target::Reference, {}},
      {"simplified", true, Task::Target::Reference, {}},
      {"blur", false, Task::Target::DefocusBlur, {"blur_size"}},
      {"sharpen", false, Task::Target::Sharpen, {}},
      {"simplified_sharpen", true, Task::Target::Sharpen, {}},
  };
  return all;
}

}  // namespace

const Task& task_named(const std::string& name) {
  for (const Task& t : tasks())
    if (t.name == name) return t;
  throw std::runtime_error("unknown task '" + name + "' (expected one of " + task_names() + ")");
}

std::string task_names() {
  std::string names;
  for (const Task& t : tasks()) names += (names.empty() ? "" : ", ") + t.name;
  return names;
}

TaskCondition TaskCondition::cropped(int margin) const {
  TaskCondition c;
  if (blur_sigma.empty()) return c;
  c.width = width - 2 * margin, c.height = height - 2 * margin;
  if (c.width <= 0 || c.height <= 0) throw std::invalid_argument("TaskCondition::cropped: margin larger than the window");
  c.blur_sigma.resize(size_t(c.width) * c.height);
  for (int y = 0; y < c.height; ++y)
    std::copy_n(blur_sigma.begin() + ptrdiff_t(size_t(y + margin) * width + margin), c.width,
                c.blur_sigma.begin() + ptrdiff_t(size_t(y) * c.width));
  return c;
}

TaskCondition task_condition(const Task& task, const DenoiseScene& scene, RenderRequest request) {
  TaskCondition c;
  if (task.target != Task::Target::DefocusBlur) return c;
  const auto depth = std::find(scene.aux_names.begin(), scene.aux_names.end(), "depth");
  if (depth == scene.aux_names.end())
    throw std::runtime_error(scene.shader_path + " has no \"depth\" aux output, which task " + task.name +
                             " blurs by (paper §5.3)");
  request.spp = 1;
  request.sigma = scene.settings.reference_sigma;
  request.trace = false;
  request.jitter_channels = false;
  const Frame frame = scene.renderer->render(request);
  const size_t plane = size_t(frame.width) * frame.height;
  const float* t = frame.aux.data() + size_t(depth - scene.aux_names.begin()) * plane;
  c.width = frame.width, c.height = frame.height;
  c.blur_sigma = defocus_sigma_map({t, plane}, frame.width, frame.height);
  return c;
}

void append_condition_planes(const Task& task, const TaskCondition& condition, Frame& frame) {
  for (const std::string& name : task.conditions) {
    if (name != "blur_size") throw std::logic_error("append_condition_planes: no plane '" + name + "'");
    if (condition.width != frame.width || condition.height != frame.height)
      throw std::invalid_argument("append_condition_planes: the condition's window is not the frame's");
    const float most = condition.blur_sigma.empty()
                           ? 0.0f
                           : *std::max_element(condition.blur_sigma.begin(), condition.blur_sigma.end());
    for (float s : condition.blur_sigma) frame.aux.push_back(most > 0 ? s / most : 0.0f);
    frame.aux_names.push_back(name);
  }
}

int sharpen_pyramid_levels(int width, int height) {
  int levels = 1;
  while (levels < LocalLaplacianOptions{}.pyramid_levels && width % (2 << (levels - 1)) == 0 &&
         height % (2 << (levels - 1)) == 0)
    ++levels;
  return levels;
}

std::vector<float> task_target(const Task& task, std::vector<float> reference, int width, int height,
                               const TaskCondition& condition) {
  if (task.target == Task::Target::Reference) return reference;
  const std::vector<float> ground_truth = quantize_8bit(reference);  // the paper's PNG ground truth
  const RgbView image{ground_truth, width, height};
  if (task.target == Task::Target::Sharpen) {
    LocalLaplacianOptions options;
    options.pyramid_levels = sharpen_pyramid_levels(width, height);
    return local_laplacian(image, options);
  }
  if (condition.width != width || condition.height != height)
    throw std::invalid_argument("task_target: the blur condition's window is not the reference's");
  return defocus_blur(image, condition.blur_sigma);
}

}  // namespace st
