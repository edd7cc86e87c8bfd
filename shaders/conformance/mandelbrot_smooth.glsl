// Conformance: a 2D fractal iteration (Mandelbrot set, smooth escape count, cosine palette).
// Sine-based hash: no.
// The view is a slowly rotating window on the seahorse valley; 2x2 supersampling is
// deliberately absent so that each pixel centre is one orbit.

const int kMaxIterations = 96;
const float kEscapeRadius2 = 256.0;

vec3 palette(float t) {
  // A smooth cosine palette: bounded derivatives, so small orbit differences stay small.
  return 0.5 + 0.5 * cos(6.2831853 * (t * vec3(1.0, 0.9, 0.8) + vec3(0.0, 0.15, 0.3)));
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  float angle = 0.1 * iTime;
  mat2 rotation = mat2(cos(angle), sin(angle), -sin(angle), cos(angle));
  vec2 c = vec2(-0.745, 0.186) + 0.35 * (rotation * uv);

  vec2 z = vec2(0.0);
  float escaped_at = -1.0;
  float smooth_count = 0.0;
  for (int i = 0; i < kMaxIterations; i++) {
    z = vec2(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) + c;
    float r2 = dot(z, z);
    if (r2 > kEscapeRadius2) {
      escaped_at = float(i);
      // Continuous escape count: log2(log2|z|) removes the integer banding.
      smooth_count = float(i) + 1.0 - log2(0.5 * log2(r2));
      break;
    }
  }

  vec3 color = vec3(0.02, 0.01, 0.05);  // inside the set
  if (escaped_at >= 0.0) {
    color = palette(0.03 * smooth_count + 0.05 * iTime);
    color *= 1.0 - exp(-0.15 * smooth_count);
  }
  fragColor = vec4(color, 1.0);
}
