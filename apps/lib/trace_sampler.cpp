#include "apps/lib/trace_sampler.h"

#include <algorithm>

#include "apps/lib/render_request.h"
#include "runtime/camera_sampler.h"
#include "runtime/render.h"

namespace st {

TraceSampler rendered_trace_sampler(const ShaderSettings& settings) {
  constexpr int kScale = 80, kViews = 4;
  return [settings](const Program& program) {
    const int w = std::max(1, settings.image_width / kScale), h = std::max(1, settings.image_height / kScale);
    const size_t pixels = size_t(w) * h, channels = program.trace.size();
    const std::vector<CameraSample> views = sample_cameras(settings.camera, "train", kViews, 1);
    const Renderer renderer(program, settings.scene);
    std::vector<float> values(channels * pixels * views.size());
    const size_t samples = pixels * views.size();
    for (size_t v = 0; v < views.size(); ++v) {
      RenderRequest r = view_request(w, h, views[v], 0);
      r.sigma = settings.input_sigma;
      r.seed = v;
      r.jitter_channels = false;
      const Frame frame = renderer.render(r);
      for (size_t c = 0; c < channels; ++c)
        std::copy_n(frame.trace.data() + c * pixels, pixels, values.data() + c * samples + v * pixels);
    }
    return values;
  };
}

}  // namespace st
