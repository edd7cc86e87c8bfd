// Hash-consing across branches: an expression first built inside a branch and reused
// outside loses its guard (and so do its operands), so skipping guarded nodes stays safe.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float x = fragCoord.x, y = 0.0, z = 0.0;
  if (x > 1.0) {
    y = sin(x) * 2.0 + (x < 3.0 ? cos(x) : x * x);
  }
  z = sin(x) * 2.0 + (x < 3.0 ? cos(x) : x * x);
  for (int i = 0; i < 2; i++) {
    if (z > 0.5) break;
    z += sin(x) * 2.0;
  }
  fragColor = vec4(y, z, sin(x) * 2.0, 1.0);
}
