// A small test shader in basic GLSL: a gradient with a ring, and two aux outputs.
out vec3 normal;
out float depth;

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = fragCoord / iResolution.xy;
  float d = length(uv - vec2(0.5));
  float ring = d < 0.3 ? 1.0 : 0.25;
  normal = vec3(uv, 1.0 - uv.x);
  depth = d;
  fragColor = vec4(uv.x * ring, uv.y, 0.5 + 0.5 * uv.x * uv.y + iTime * 0.0, 1.0);
}
