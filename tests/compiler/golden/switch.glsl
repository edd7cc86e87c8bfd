// switch on an int with fallthrough and default.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  int k = int(fragCoord.x);
  float r = 0.0;
  switch (k) {
    case 0: r = 1.0;
    case 1: r += 2.0; break;
    default: r = iTime;
  }
  fragColor = vec4(r);
}
