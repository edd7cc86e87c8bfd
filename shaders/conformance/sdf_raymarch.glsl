// Conformance: a ray-marched SDF scene. Sphere tracing with an early `break`, normals by
// central differences of the distance field, a soft-shadow march toward the light, and
// the auxiliary outputs normal and depth as global `out` variables.
// Sine-based hash: no.

out vec3 normal;
out float depth;

const int kMarchSteps = 80;
const int kShadowSteps = 24;
const float kFar = 30.0;

float sd_box(vec3 p, vec3 half_size) {
  vec3 q = abs(p) - half_size;
  return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0);
}

float sd_torus(vec3 p, vec2 radii) {
  vec2 q = vec2(length(p.xz) - radii.x, p.y);
  return length(q) - radii.y;
}

// Distance to the scene; material id in .y (0 floor, 1 sphere, 2 box, 3 torus).
vec2 scene(vec3 p) {
  vec2 hit = vec2(p.y + 1.0, 0.0);
  float sphere = length(p - vec3(-1.2, 0.0, 0.0)) - 1.0;
  if (sphere < hit.x) hit = vec2(sphere, 1.0);
  float box = sd_box(p - vec3(1.3, -0.25, 0.4), vec3(0.75)) - 0.05;
  if (box < hit.x) hit = vec2(box, 2.0);
  float torus = sd_torus(p - vec3(-0.6, -0.75, 2.1), vec2(0.7, 0.25));
  if (torus < hit.x) hit = vec2(torus, 3.0);
  return hit;
}

vec3 scene_normal(vec3 p) {
  const float h = 1e-3;
  vec2 e = vec2(h, 0.0);
  return normalize(vec3(scene(p + e.xyy).x - scene(p - e.xyy).x,
                        scene(p + e.yxy).x - scene(p - e.yxy).x,
                        scene(p + e.yyx).x - scene(p - e.yyx).x));
}

// Penumbra estimate of the classic soft-shadow march: the narrowest cone toward the light.
float soft_shadow(vec3 origin, vec3 dir) {
  float shade = 1.0;
  float t = 0.02;
  for (int i = 0; i < kShadowSteps; i++) {
    float d = scene(origin + t * dir).x;
    shade = min(shade, 8.0 * d / t);
    t += clamp(d, 0.02, 0.5);
    if (shade < 0.001 || t > 10.0) break;
  }
  return clamp(shade, 0.0, 1.0);
}

vec3 material_color(float id, vec3 p) {
  if (id < 0.5) {
    float checker = mod(floor(p.x) + floor(p.z), 2.0);
    return mix(vec3(0.25), vec3(0.7), checker);
  }
  if (id < 1.5) return vec3(0.85, 0.3, 0.2);
  if (id < 2.5) return vec3(0.2, 0.5, 0.85);
  return vec3(0.9, 0.75, 0.3);
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  float a = 0.2 * iTime;
  vec3 eye = vec3(5.0 * sin(a), 1.6, 5.0 * cos(a));
  vec3 forward = normalize(vec3(0.0, -0.3, 0.0) - eye);
  vec3 right = normalize(cross(forward, vec3(0.0, 1.0, 0.0)));
  vec3 up = cross(right, forward);
  vec3 dir = normalize(uv.x * right + uv.y * up + 1.8 * forward);

  float t = 0.0;
  vec2 hit = vec2(kFar, -1.0);
  for (int i = 0; i < kMarchSteps; i++) {
    vec2 h = scene(eye + t * dir);
    if (h.x < 1e-3 * t) {
      hit = vec2(t, h.y);
      break;
    }
    t += h.x;
    if (t > kFar) break;
  }

  vec3 sky = mix(vec3(0.75, 0.85, 1.0), vec3(0.3, 0.45, 0.8), clamp(dir.y * 2.0, 0.0, 1.0));
  vec3 color = sky;
  normal = vec3(0.0);
  depth = kFar;
  if (hit.y >= 0.0) {
    vec3 p = eye + hit.x * dir;
    vec3 n = scene_normal(p);
    vec3 light = normalize(vec3(0.6, 0.8, 0.3));
    float diffuse = max(dot(n, light), 0.0) * soft_shadow(p + 2e-3 * n, light);
    float ambient = 0.5 + 0.5 * n.y;
    vec3 halfway = normalize(light - dir);
    float specular = pow(max(dot(n, halfway), 0.0), 32.0) * diffuse;
    vec3 albedo = material_color(hit.y, p);
    color = albedo * (0.15 * ambient + 0.9 * diffuse) + 0.3 * specular;
    color = mix(color, sky, 1.0 - exp(-0.002 * hit.x * hit.x));
    normal = n;
    depth = hit.x;
  }
  fragColor = vec4(sqrt(clamp(color, 0.0, 1.0)), 1.0);
}
