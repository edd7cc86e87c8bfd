// Where the interpreter-side Mesa comparisons sample a conformance shader, and what our
// reference interpreter gives there: the grid, the window of whole pixels for a shader that
// takes derivatives, and the inputs mesa_render sets. Shared by the conformance test and the
// GLSL emitter's test, which holds Mesa's render of an emitted shader to the original's bar.
// Include only from test files (needs SHADETRACE_SOURCE_DIR / SHADETRACE_BINARY_DIR).
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "compiler/interpreter.h"
#include "tests/tools/conformance_suite.h"
#include "tests/tools/mesa_oracle.h"

namespace st::tools {

// The 32x32 grid spans the whole 960x640 image (every 30th column, every 20th row).
inline MesaSampling conformance_grid() {
  MesaSampling s;
  s.columns = 32;
  s.rows = 32;
  s.image_width = 960;
  s.image_height = 640;
  s.stride_x = 30;
  s.stride_y = 20;
  s.time = kConformanceTime;
  return s;
}

// A shader that takes derivatives needs its quad neighbours where Mesa has them: a 32x32
// window of whole pixels at the image centre, at even pixel indices so that Mesa's 2x2
// quads are the image's (compiler/ir.h, InputKind::QuadParity).
inline MesaSampling derivative_window() {
  MesaSampling s = conformance_grid();
  s.stride_x = s.stride_y = 1;
  s.x0 = 464;
  s.y0 = 304;
  return s;
}

inline MesaSampling conformance_sampling(const Program& program) {
  return takes_derivatives(program) ? derivative_window() : conformance_grid();
}

// Values of Program::inputs for one pixel, with the uniforms mesa_render sets. An input it
// does not set (a per-pixel one) is named in *unknown.
inline std::vector<Value> mesa_inputs(const Program& program, const MesaSampling& s,
                                      std::array<float, 2> frag_coord, std::string* unknown) {
  std::vector<Value> values;
  for (const InputSlot& slot : program.inputs) {
    Value v = Value::f(0.0f);
    if (slot.kind == InputKind::FragCoord) {
      v = Value::f(frag_coord[size_t(slot.component)]);
    } else if (slot.kind == InputKind::QuadParity) {
      v = Value::f(float(int(std::floor(frag_coord[size_t(slot.component)])) & 1));
    } else if (slot.name == "iResolution") {
      float res[3] = {float(s.image_width), float(s.image_height), 1.0f};
      v = Value::f(res[slot.component]);
    } else if (slot.name == "iTime") {
      v = Value::f(s.time);
    } else if (slot.name == "iTimeDelta") {
      v = Value::f(1.0f / 60.0f);
    } else if (slot.name == "iFrame") {
      v = Value::i(s.frame);
    } else if (slot.name == "iMouse" || slot.name.rfind("iChannelResolution", 0) == 0) {
      v = slot.type == Type::F32 ? Value::f(0.0f) : Value::i(0);
    } else {
      *unknown = slot.name;
    }
    values.push_back(v);
  }
  return values;
}

// Our reference interpreter's fragColor at every grid sample, in mesa_render's layout.
inline std::vector<float> interpret_grid(const Program& program, const MesaSampling& s, std::string* unknown) {
  std::vector<float> rgba(s.count() * 4);
  const Output& color = program.outputs.at(0);
  for (int j = 0; j < s.rows; ++j)
    for (int i = 0; i < s.columns; ++i) {
      std::vector<Value> inputs = mesa_inputs(program, s, s.frag_coord(i, j), unknown);
      std::vector<Value> values = interpret(program.graph, inputs);
      for (size_t c = 0; c < 4; ++c)
        rgba[(size_t(j) * s.columns + i) * 4 + c] = values[color.components.at(c)].as_f();
    }
  return rgba;
}

}  // namespace st::tools
