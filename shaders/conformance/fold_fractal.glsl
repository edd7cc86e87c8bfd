// Conformance (heavy): a domain-folding fractal in the manner of Shadertoy's Mandelbox and
// kaleidoscopic IFS scenes. The distance estimate folds space 12 times per evaluation (box
// fold by clamp, sphere fold by a radius test, scale and offset, a running derivative),
// the ray march takes up to 120 such evaluations with an early `break`, and the normal four
// more; orbit-trap colouring and a cheap ambient-occlusion term from the step count.
// Sine-based hash: no.

out float depth;

const int kFolds = 12;
const int kMarchSteps = 120;
const float kScale = -2.2;

// Distance estimate of the folded set; the orbit trap (closest approach to the origin and
// to the plane y = 0) in .yz.
vec3 fractal(vec3 p) {
  vec3 z = p;
  float dr = 1.0;
  float trap_origin = 1e3, trap_plane = 1e3;
  for (int i = 0; i < kFolds; i++) {
    z = clamp(z, -1.0, 1.0) * 2.0 - z;  // box fold
    float r2 = dot(z, z);
    if (r2 < 0.25) {                     // sphere fold: inner radius
      z *= 4.0;
      dr *= 4.0;
    } else if (r2 < 1.0) {               // outer radius
      z /= r2;
      dr /= r2;
    }
    z = z * kScale + p;
    dr = dr * abs(kScale) + 1.0;
    trap_origin = min(trap_origin, dot(z, z));
    trap_plane = min(trap_plane, abs(z.y));
  }
  return vec3(length(z) / abs(dr), trap_origin, trap_plane);
}

vec3 fractal_normal(vec3 p) {
  const vec2 k = vec2(1.0, -1.0);
  const float h = 2e-3;
  return normalize(k.xyy * fractal(p + k.xyy * h).x + k.yyx * fractal(p + k.yyx * h).x +
                   k.yxy * fractal(p + k.yxy * h).x + k.xxx * fractal(p + k.xxx * h).x);
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  float angle = 0.3 * iTime;
  vec3 origin = vec3(5.5 * sin(angle), 2.0, 5.5 * cos(angle));
  vec3 forward = normalize(-origin);
  vec3 right = normalize(cross(forward, vec3(0.0, 1.0, 0.0)));
  vec3 up = cross(right, forward);
  vec3 dir = normalize(uv.x * right + uv.y * up + 1.8 * forward);

  float t = 0.0;
  float steps = 0.0;
  vec3 hit = vec3(1e3);
  for (int i = 0; i < kMarchSteps; i++) {
    hit = fractal(origin + t * dir);
    if (hit.x < 1e-3 * t || t > 20.0) break;
    t += hit.x;
    steps += 1.0;
  }
  vec3 sky = mix(vec3(0.55, 0.6, 0.7), vec3(0.1, 0.12, 0.2), 0.5 + 0.5 * dir.y);
  vec3 col = sky;
  depth = 20.0;
  if (t <= 20.0) {
    vec3 p = origin + t * dir;
    vec3 n = fractal_normal(p);
    vec3 light = normalize(vec3(0.6, 0.8, -0.3));
    float diffuse = max(dot(n, light), 0.0);
    float ambient = 1.0 - steps / float(kMarchSteps);
    vec3 albedo = mix(vec3(0.9, 0.55, 0.25), vec3(0.2, 0.45, 0.8), clamp(sqrt(hit.y) * 0.25, 0.0, 1.0));
    albedo = mix(albedo, vec3(0.95), clamp(1.0 - 4.0 * hit.z, 0.0, 1.0));
    col = albedo * (0.15 + 0.85 * diffuse) * ambient;
    col = mix(col, sky, 1.0 - exp(-0.004 * t * t));
    depth = t;
  }
  fragColor = vec4(pow(col, vec3(0.4545)), 1.0);
}
