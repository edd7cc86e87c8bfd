// A data-dependent loop with loop_max, a loop_class override and a black-box function.
#pragma shadetrace blackbox shade
float shade(float x) { return x * x + 1.0; }
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float t = 0.0;
#pragma shadetrace loop_max 3
#pragma shadetrace loop_class iterative
  while (t < iTime) {
    t += shade(fragCoord.x);
  }
  fragColor = vec4(t);
}
