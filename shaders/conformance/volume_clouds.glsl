// Conformance (heavy): volumetric clouds in the manner of Shadertoy's cloud scenes. A slab
// of fbm density (value noise of 4 octaves from an integer hash) is ray marched in 32
// steps with front-to-back compositing and an early exit once opaque; each sample that is
// inside a cloud marches 3 more steps towards the sun for its light, with a
// Henyey-Greenstein phase and a sky and sun behind.
// Sine-based hash: no.

const int kViewSteps = 32;
const int kLightSteps = 3;
const int kOctaves = 4;

// Integer hash of a lattice point (a "lowbias" mix), in [0, 1).
float hash13(vec3 p) {
  uvec3 q = uvec3(ivec3(p) + 32768);
  uint h = q.x * 0x8da6b343u ^ q.y * 0xd8163841u ^ q.z * 0xcb1ab31fu;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return float(h >> 8) * (1.0 / 16777216.0);
}

float value_noise(vec3 p) {
  vec3 cell = floor(p);
  vec3 f = p - cell;
  vec3 u = f * f * (3.0 - 2.0 * f);
  float a = mix(hash13(cell), hash13(cell + vec3(1, 0, 0)), u.x);
  float b = mix(hash13(cell + vec3(0, 1, 0)), hash13(cell + vec3(1, 1, 0)), u.x);
  float c = mix(hash13(cell + vec3(0, 0, 1)), hash13(cell + vec3(1, 0, 1)), u.x);
  float d = mix(hash13(cell + vec3(0, 1, 1)), hash13(cell + vec3(1, 1, 1)), u.x);
  return mix(mix(a, b, u.y), mix(c, d, u.y), u.z);
}

// Cloud density at p: fbm shaped by the slab 1 < y < 3, drifting with time.
float density(vec3 p) {
  vec3 q = p + vec3(0.4 * iTime, 0.0, 0.15 * iTime);
  float sum = 0.0, amplitude = 0.5;
  for (int i = 0; i < kOctaves; i++) {
    sum += amplitude * value_noise(q);
    q = q * 2.03 + vec3(1.7, -0.4, 2.3);
    amplitude *= 0.5;
  }
  float slab = clamp(1.0 - abs(p.y - 2.0), 0.0, 1.0);
  return max(sum * slab - 0.28, 0.0) * 3.0;
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  vec3 origin = vec3(0.0, 0.4, 0.0);
  vec3 dir = normalize(vec3(uv.x, uv.y * 0.6 + 0.62, 1.5));
  vec3 sun = normalize(vec3(-0.5, 0.35, 0.8));
  float mu = dot(dir, sun);
  const float g = 0.6;
  float phase = (1.0 - g * g) / (4.0 * 3.14159 * pow(1.0 + g * g - 2.0 * g * mu, 1.5));

  vec3 sky = mix(vec3(0.75, 0.82, 0.9), vec3(0.25, 0.45, 0.8), clamp(dir.y * 1.5, 0.0, 1.0));
  sky += vec3(1.0, 0.8, 0.5) * pow(max(mu, 0.0), 64.0);
  // The slab along the ray: from y = 1 to y = 3 (the camera is below it).
  float t0 = (1.0 - origin.y) / max(dir.y, 1e-3), t1 = (3.0 - origin.y) / max(dir.y, 1e-3);
  float step_length = min(t1 - t0, 12.0) / float(kViewSteps);
  vec3 light = vec3(0.0);
  float transmittance = 1.0;
  for (int i = 0; i < kViewSteps; i++) {
    vec3 p = origin + (t0 + (float(i) + 0.5) * step_length) * dir;
    float d = density(p);
    if (d > 0.0) {
      float shade = 0.0;
      for (int j = 0; j < kLightSteps; j++) shade += density(p + sun * (0.15 + 0.3 * float(j)));
      vec3 lit = vec3(1.0, 0.95, 0.85) * exp(-1.6 * shade) * (0.4 + 8.0 * phase) + vec3(0.25, 0.3, 0.4);
      float absorbed = 1.0 - exp(-d * step_length);
      light += transmittance * absorbed * lit;
      transmittance *= 1.0 - absorbed;
      if (transmittance < 0.02) break;
    }
  }
  vec3 col = sky * transmittance + light;
  fragColor = vec4(pow(col / (1.0 + col), vec3(0.4545)), 1.0);
}
