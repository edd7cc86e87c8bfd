// Compile speed: a ray-marching shader (sphere tracing with early break, normals by
// central differences, a soft-shadow march, 3x3 supersampling) that unrolls to well over
// 100k SSA nodes, compiled 5 times; prints the median time and nodes per second.
// Target (issue 2): under 1 s for at least 100k nodes.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "compiler/compile.h"

namespace {

const char* kShader = R"glsl(
const int kSteps = 160;
const int kShadowSteps = 48;

float sd_box(vec3 p, vec3 b) { vec3 q = abs(p) - b; return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0); }
float sd_torus(vec3 p, vec2 t) { vec2 q = vec2(length(p.xz) - t.x, p.y); return length(q) - t.y; }
mat2 rot(float a) { float c = cos(a), s = sin(a); return mat2(c, s, -s, c); }

float scene(vec3 p) {
  float d = p.y + 1.0;
  d = min(d, length(p - vec3(-1.2, 0.0, 0.0)) - 1.0);
  vec3 q = p - vec3(1.3, -0.25, 0.4);
  q.xz *= rot(0.6);
  d = min(d, sd_box(q, vec3(0.75)) - 0.05);
  d = min(d, sd_torus(p - vec3(-0.6, -0.75, 2.1), vec2(0.7, 0.25)));
  return d;
}

vec3 normal_at(vec3 p) {
  vec2 e = vec2(1e-3, 0.0);
  return normalize(vec3(scene(p + e.xyy) - scene(p - e.xyy), scene(p + e.yxy) - scene(p - e.yxy),
                        scene(p + e.yyx) - scene(p - e.yyx)));
}

float shadow(vec3 o, vec3 d) {
  float s = 1.0, t = 0.02;
  for (int i = 0; i < kShadowSteps; i++) {
    float h = scene(o + t * d);
    s = min(s, 8.0 * h / t);
    t += clamp(h, 0.02, 0.5);
    if (h < 1e-4 || t > 20.0) break;
  }
  return clamp(s, 0.0, 1.0);
}

vec3 render(vec2 uv) {
  vec3 ro = vec3(0.0, 0.5, -5.0);
  vec3 rd = normalize(vec3(uv, 1.6));
  float t = 0.0;
  bool hit = false;
  for (int i = 0; i < kSteps; i++) {
    float d = scene(ro + t * rd);
    if (d < 1e-3) { hit = true; break; }
    t += d;
    if (t > 30.0) break;
  }
  vec3 col = vec3(0.6, 0.7, 0.9);
  if (hit) {
    vec3 p = ro + t * rd;
    vec3 n = normal_at(p);
    vec3 l = normalize(vec3(0.5, 0.8, -0.3));
    col = vec3(0.8, 0.6, 0.4) * max(dot(n, l), 0.0) * shadow(p + 0.01 * n, l) + 0.1;
  }
  return col;
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec3 acc = vec3(0.0);
  for (int j = 0; j < 3; j++)
    for (int i = 0; i < 3; i++) {
      vec2 uv = (fragCoord + vec2(float(i), float(j)) / 3.0 - 0.5 * iResolution.xy) / iResolution.y;
      acc += render(uv);
    }
  fragColor = vec4(pow(acc / 9.0, vec3(0.4545)), 1.0);
}
)glsl";

}  // namespace

int main() {
  std::vector<double> seconds;
  size_t nodes = 0, lowered = 0;
  for (int run = 0; run < 5; ++run) {
    auto t0 = std::chrono::steady_clock::now();
    st::CompileResult r = st::compile_source(kShader, "bench_raymarch.glsl");
    auto t1 = std::chrono::steady_clock::now();
    if (!r.ok()) {
      std::fputs(r.format_diagnostics().c_str(), stderr);
      return 1;
    }
    seconds.push_back(std::chrono::duration<double>(t1 - t0).count());
    nodes = r.program->graph.size();
    lowered = r.program->trace.size();
  }
  std::sort(seconds.begin(), seconds.end());
  double median = seconds[2];
  std::printf("compile_speed: ray-marching shader, %zu nodes after DCE (%zu non-constant)\n", nodes, lowered);
  std::printf("compile_speed: median of 5 compiles %.3f s (min %.3f, max %.3f)\n", median, seconds.front(), seconds.back());
  std::printf("compile_speed: %.0f nodes/s; target < 1 s for >= 100k nodes: %s\n", double(nodes) / median,
              nodes >= 100000 && median < 1.0 ? "met" : "NOT met");
  return 0;
}
