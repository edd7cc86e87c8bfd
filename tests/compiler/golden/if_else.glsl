// Both branches computed, merged with select; guards on branch-only nodes.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float v = fragCoord.x;
  if (v > 1.0) {
    v = v * 3.0;
  } else {
    v = v - 1.0;
  }
  fragColor = vec4(v);
}
