// Conformance: loop conditions that mix data with a bounded counter, written as people write
// them on Shadertoy, with no pragma: the counter's test bounds the unrolling, the data test
// decides per pixel, and the side effects of the failing check (`++i`, `steps++`) happen.
// Sine-based hash: no.
// Three escape-time loops of one Julia set, each in its own channel, so that a wrong count
// (one iteration more or less, a missing final increment) shows as a wrong band.

const int kMaxIterations = 48;

vec2 julia_step(vec2 z, vec2 c) { return vec2(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) + c; }

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  vec2 c = vec2(-0.8, 0.156) + 0.02 * vec2(cos(0.3 * iTime), sin(0.3 * iTime));

  // while (data && counter < const)
  vec2 z = 1.2 * uv;
  int n = 0;
  while (dot(z, z) <= 4.0 && n < kMaxIterations) {
    z = julia_step(z, c);
    n++;
  }

  // for (; ++counter <= bound && data;): the counter is a float, incremented by the check
  float i = 0.0;
  vec2 w = 1.2 * uv.yx;
  for (; ++i <= 40.0 && dot(w, w) < 4.0;) w = julia_step(w, c);

  // for (init; data && counter++ < bound;): the increment only where the data test passed
  float size = 1.0 + dot(uv, uv);
  int steps = 0;
  for (int k = 0; size > 0.02 && steps++ < 64;) size *= 0.9;

  fragColor = vec4(float(n) / float(kMaxIterations), i / 41.0, float(steps) / 65.0, 1.0);
}
