// Turns a shader in shadetrace's dialect (Shadertoy-style `mainImage`, optional
// `#pragma shadetrace ...` lines, global `out` aux variables) into a complete GLSL ES 3.00
// fragment shader that a real GLSL implementation (Mesa) compiles unchanged otherwise.
#pragma once

#include <string>
#include <string_view>

namespace st::tools {

struct WrappedShader {
  std::string fragment_source;  // complete fragment shader
  std::string error;            // non-empty: the dialect source cannot be wrapped
};

// The wrapper keeps the user's line numbers (a `#line 1` precedes the user text and every
// removed line is replaced by an empty one), so GL info logs point at the original file.
// Global `out` declarations become plain globals (the aux outputs are not framebuffer
// outputs here); `#version` and `#pragma shadetrace` lines are blanked. A global `in`
// declaration (a renderer-provided per-pixel input) cannot be reproduced and is an error.
//
// The generated main() evaluates mainImage at
//   fragCoord = st_origin + (gl_FragCoord.xy - 0.5) * st_stride + 0.5
// so a small framebuffer can sample a window or a sparse grid of pixel centres of a larger
// image (uniforms st_origin: vec2, st_stride: vec2). Everything is integer-valued until the
// final +0.5, so the coordinates are exact.
WrappedShader wrap_shadertoy_source(std::string_view dialect_source);

}  // namespace st::tools
