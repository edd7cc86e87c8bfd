// Conformance: a Julia set iterated as shaders write it, z = mat2(z, -z.y, z.x) * z + c, with
// the escape count coloured by a step palette (no smoothing: a colour jumps where one orbit
// escapes one iteration earlier, so one rounding decides a pixel).
// Sine-based hash: no.
// Mesa's floating point: yes (docs/MESA_FP.md). Mesa moves the constant c into the
// product's sum, (x*x + c.x) - y*y and (y*x + c.y) + y*x, which strict evaluation rounds
// otherwise; many iterations of a chaotic map turn that one rounding into a different
// picture near the set's boundary.

const int kIterations = 160;

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 z = 1.6 * (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  const vec2 c = vec2(-0.8, 0.156);
  float escaped = float(kIterations);
  for (int i = 0; i < kIterations; ++i) {
    z = mat2(z, -z.y, z.x) * z + c;
    if (dot(z, z) > 4.0) {
      escaped = float(i);
      break;
    }
  }
  float band = mod(escaped, 8.0) / 7.0;
  vec3 col = escaped >= float(kIterations) ? vec3(0.05, 0.02, 0.1) : vec3(band, 0.5 * band + 0.25, 1.0 - band);
  fragColor = vec4(col, 1.0);
}
