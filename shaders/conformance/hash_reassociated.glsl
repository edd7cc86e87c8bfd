// Conformance: a sine hash fed by a sum with two constants, fract(sin(x * 7.123 + 4.1 + 17.0) *
// 43758.5453), on a lattice of cells, as value noise is seeded in many shaders.
// Sine-based hash: YES (fract(sin(x) * 43758.5453)): it magnifies last-bit differences of
// sin(), so implementations agree only where the hash argument is small.
// Mesa's floating point: yes (docs/MESA_FP.md). Mesa adds the two constants first,
// x * 7.123 + 21.1, which rounds once less than (x * 7.123 + 4.1) + 17.0: a different
// argument, so a different hash, in every cell where that rounding differs.

float hash(float x) { return fract(sin(x * 7.123 + 4.1 + 17.0) * 43758.5453); }

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 cell = floor(fragCoord / 16.0);
  float x = cell.x + 61.0 * cell.y;
  float h = hash(0.01 * x);
  fragColor = vec4(h, hash(0.01 * x + 0.5), 0.5 * h + 0.25, 1.0);
}
