// Structs and arrays are scalarised; a dynamic index becomes a select chain.
struct M { vec2 uv; float k[2]; };
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  M m = M(fragCoord, float[2](1.0, iTime));
  int i = int(fragCoord.y);
  m.k[i] = 5.0;
  fragColor = vec4(m.uv, m.k[0], m.k[1]);
}
