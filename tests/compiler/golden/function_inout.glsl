// Inlining with in/out/inout parameters and an early return.
float f(inout float a, out float b, float c) {
  a += c;
  b = a * c;
  if (a > 2.0) return a;
  return -a;
}
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float a = fragCoord.x, b;
  float r = f(a, b, fragCoord.y);
  fragColor = vec4(a, b, r, 1.0);
}
