// Macros, a const global and auxiliary outputs.
#define SQR(x) ((x) * (x))
const float kScale = SQR(2.0);
out float depth;
out vec3 normal;
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  depth = SQR(fragCoord.x) * kScale;
  normal = vec3(0.0, 1.0, 0.0);
  fragColor = vec4(depth);
}
