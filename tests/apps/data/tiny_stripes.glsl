// A small, fast plane shader for the train/infer tests: aliased stripes and a ring pattern,
// so 1-spp renders are noisy and a denoiser has something to learn.
in vec3 hitPosition;
in float hitMask;
in float hitDistance;

out float depth;

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 p = hitPosition.xy;
  float stripes = step(0.5, fract(p.x * 0.7 + 0.3 * sin(p.y * 0.5 + iTime)));
  float rings = 0.5 + 0.5 * cos(length(p) * 2.0);
  vec3 col = mix(vec3(0.9, 0.3, 0.1), vec3(0.1, 0.4, 0.9), stripes) * rings;
  fragColor = vec4(hitMask > 0.5 ? col : vec3(0.0), 1.0);
  depth = hitDistance;
}
