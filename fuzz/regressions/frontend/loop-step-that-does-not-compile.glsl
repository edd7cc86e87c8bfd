// A constant loop unrolled with a data-dependent break: active masks, carried values.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float t = 0.0;
  for (int i = 0; i < 3; iif++) {
    t += fragCoord.x;
    if (t > iTime) break;
  }
  fragColor = vec3(t);
}
