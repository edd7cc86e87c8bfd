// Swizzle read and write, compound assignment, scalar broadcast.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec3 p = vec3(fragCoord, 1.0);
  p.xz *= 2.0;
  fragColor = p.zyxx;
}
