// Conformance (heavy): a Whitted-style analytic ray tracer in the manner of Shadertoy's
// sphere scenes. Twelve spheres and a checkered plane are intersected in closed form, the
// ray bounces up to 5 times off mirror-like spheres, and every hit casts a shadow ray to
// each of 2 lights through all twelve spheres; Fresnel-weighted reflections, a struct for
// the hit record and an array of sphere centres.
// Sine-based hash: no.

out vec3 normal;
out float depth;

const int kSpheres = 12;
const int kBounces = 5;

struct Hit {
  float t;
  vec3 n;
  int id;  // -1 none, 0 the plane, 1 + k sphere k
};

vec4 sphere(int k) {  // centre and radius, moving with time
  float a = float(k) * 0.5236 + 0.2 * iTime;
  float ring = k < 6 ? 2.2 : 4.0;
  return vec4(ring * cos(a), 0.5 + 0.35 * float(k % 3), ring * sin(a) + 6.0, 0.45 + 0.08 * float(k % 4));
}

float hit_sphere(vec3 o, vec3 d, vec4 s) {
  vec3 oc = o - s.xyz;
  float b = dot(oc, d);
  float c = dot(oc, oc) - s.w * s.w;
  float h = b * b - c;
  if (h < 0.0) return -1.0;
  h = sqrt(h);
  float t = -b - h;
  return t > 1e-3 ? t : (-b + h > 1e-3 ? -b + h : -1.0);
}

Hit trace(vec3 o, vec3 d) {
  Hit hit = Hit(1e4, vec3(0.0), -1);
  if (d.y < 0.0) {
    float t = -o.y / d.y;
    if (t > 1e-3 && t < hit.t) hit = Hit(t, vec3(0.0, 1.0, 0.0), 0);
  }
  for (int k = 0; k < kSpheres; k++) {
    vec4 s = sphere(k);
    float t = hit_sphere(o, d, s);
    if (t > 0.0 && t < hit.t) hit = Hit(t, normalize(o + t * d - s.xyz), 1 + k);
  }
  return hit;
}

float shadow(vec3 p, vec3 to_light, float distance_to_light) {
  for (int k = 0; k < kSpheres; k++) {
    float t = hit_sphere(p, to_light, sphere(k));
    if (t > 0.0 && t < distance_to_light) return 0.0;
  }
  return 1.0;
}

vec3 albedo(Hit hit, vec3 p) {
  if (hit.id == 0) return mod(floor(p.x) + floor(p.z), 2.0) < 1.0 ? vec3(0.85) : vec3(0.15, 0.2, 0.25);
  float k = float(hit.id - 1);
  return 0.5 + 0.5 * cos(vec3(0.0, 2.1, 4.2) + 0.9 * k);
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  vec3 o = vec3(0.0, 2.2, -1.5);
  vec3 d = normalize(vec3(uv.x, uv.y - 0.35, 1.6));
  vec3 lights[2] = vec3[2](vec3(-4.0, 6.0, 2.0), vec3(5.0, 4.0, 9.0));
  vec3 col = vec3(0.0), weight = vec3(1.0);
  normal = vec3(0.0);
  depth = 1e4;
  for (int bounce = 0; bounce < kBounces; bounce++) {
    Hit hit = trace(o, d);
    if (hit.id < 0) {
      col += weight * mix(vec3(0.6, 0.7, 0.85), vec3(0.2, 0.3, 0.6), clamp(d.y, 0.0, 1.0));
      break;
    }
    vec3 p = o + hit.t * d;
    if (bounce == 0) {
      normal = hit.n;
      depth = hit.t;
    }
    vec3 base = albedo(hit, p);
    vec3 direct = vec3(0.08);
    for (int l = 0; l < 2; l++) {
      vec3 to_light = lights[l] - p;
      float dist = length(to_light);
      to_light /= dist;
      float lambert = max(dot(hit.n, to_light), 0.0);
      if (lambert > 0.0) direct += 0.6 * lambert * shadow(p + 1e-3 * hit.n, to_light, dist);
    }
    float fresnel = 0.04 + 0.96 * pow(1.0 - max(dot(-d, hit.n), 0.0), 5.0);
    float reflectivity = hit.id == 0 ? 0.25 * fresnel : mix(0.3, 1.0, fresnel);
    col += weight * (1.0 - reflectivity) * base * direct;
    weight *= reflectivity * (hit.id == 0 ? vec3(1.0) : base);
    o = p + 1e-3 * hit.n;
    d = reflect(d, hit.n);
  }
  fragColor = vec4(pow(col, vec3(0.4545)), 1.0);
}
