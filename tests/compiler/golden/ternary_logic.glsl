// ?: and short-circuit && / ||.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  bool a = fragCoord.x > 0.5 && fragCoord.y < 2.0;
  bool b = fragCoord.x > 3.0 || a;
  fragColor = vec4(a ? 1.0 : fragCoord.y, b ? 2.0 : 3.0, 0.0, 1.0);
}
