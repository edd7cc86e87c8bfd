// Column-major matrices: m * v and v * m.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  mat2 m = mat2(fragCoord, 1.0, iTime);
  vec2 a = m * fragCoord;
  vec2 b = fragCoord * m;
  fragColor = vec4(a, b);
}
