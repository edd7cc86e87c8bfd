// The cluster strategy's sample points taken from real renders: the trace at every pixel of
// small renders of a few training views of the shader (compiler/passes/cluster_channels.h),
// so that channels are grouped by how they move over the pixels users see, not over random
// inputs. train, infer and shadec render (with settings) cluster on these.
#pragma once

#include "apps/lib/shader_settings.h"
#include "compiler/passes/cluster_channels.h"

namespace st {

// Renders the trace of whatever program it is given with the settings' scene, at 1/80 of
// the settings' image size (the camera's rays depend on pixel coordinates relative to the
// image size only), for the first 4 views of the "train" split with seed 1.
TraceSampler rendered_trace_sampler(const ShaderSettings& settings);

}  // namespace st
