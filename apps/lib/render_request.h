// The one place a task's render request is put together from a view: the image the camera
// sees, the window of it to evaluate, the view's camera and time. Everything else keeps
// RenderRequest's defaults for the caller to set (spp, sigma, seed, trace, margin).
#pragma once

#include "runtime/camera_sampler.h"
#include "runtime/render.h"

namespace st {

// A window in image pixels; width or height 0 stands for the whole image.
struct ImageWindow {
  int x0 = 0, y0 = 0, width = 0, height = 0;
};

inline RenderRequest view_request(int image_width, int image_height, const CameraSample& view, int threads,
                                  const ImageWindow& window = {}) {
  RenderRequest r;
  r.image_width = image_width;
  r.image_height = image_height;
  const bool whole = window.width == 0 || window.height == 0;
  r.x0 = whole ? 0 : window.x0;
  r.y0 = whole ? 0 : window.y0;
  r.width = whole ? image_width : window.width;
  r.height = whole ? image_height : window.height;
  r.camera = view.camera;
  r.time = view.time;
  r.threads = threads;
  return r;
}

}  // namespace st
