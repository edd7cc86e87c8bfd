// Conformance: polar coordinates through atan(y, x) (llvmpipe's atan is approximate), a
// `switch` on an int with fall-through and default, `while` and `do`/`while` loops,
// `continue`, the ternary operator, and vector relational built-ins. The picture: a
// flower of petals coloured by petal class over concentric rings.
// Sine-based hash: no.

const int kPetals = 7;

vec3 petal_color(int petal_class) {
  vec3 c = vec3(0.0);
  switch (petal_class) {
    case 0:
      c = vec3(0.95, 0.35, 0.3);
      break;
    case 1:
      c.g = 0.2;  // falls through: class 1 is class 2 with a touch of green
    case 2:
      c += vec3(0.3, 0.45, 0.95);
      break;
    default:
      c = vec3(0.95, 0.8, 0.35);
  }
  return c;
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 p = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  float r = length(p);
  float a = atan(p.y, p.x) + 0.2 * iTime;

  // Petal outline: r < 0.6 + 0.25 cos(k a), continuous across atan's branch cut.
  float outline = 0.6 + 0.25 * cos(float(kPetals) * a);
  float inside = 1.0 - smoothstep(-0.01, 0.01, r - outline);
  float sector = fract(a / 6.2831853 * float(kPetals) + 0.5);
  int petal = int(floor(mod(a / 6.2831853 * float(kPetals) + 0.5, float(kPetals))));
  vec3 color = petal_color(petal % 3) * (0.55 + 0.45 * (1.0 - abs(2.0 * sector - 1.0)));

  // Background rings: sum a few octaves, skipping the even ones with `continue`.
  vec3 background = vec3(0.05, 0.06, 0.1);
  int octave = 0;
  #pragma shadetrace loop_max 6
  while (octave < 6) {
    octave++;
    if (octave % 2 == 0) continue;
    float ring = 0.5 + 0.5 * cos(float(octave) * 9.0 * r - iTime);
    background += 0.08 * ring * vec3(0.4, 0.5, 0.9) / float(octave);
  }

  // Centre: a disc whose radius is found by bisection in a do/while loop.
  float lo = 0.0, hi = 0.5;
  int steps = 0;
  #pragma shadetrace loop_max 12
  do {
    float mid = 0.5 * (lo + hi);
    bool too_big = mid * mid > 0.02;
    lo = too_big ? lo : mid;
    hi = too_big ? mid : hi;
    steps++;
  } while (steps < 12);
  float centre = 1.0 - smoothstep(lo - 0.01, lo + 0.01, r);

  color = mix(background, color, inside);
  color = mix(color, vec3(1.0, 0.95, 0.6), centre);
  bvec3 saturated = greaterThan(color, vec3(1.0));
  color = any(saturated) ? min(color, vec3(1.0)) : color;
  fragColor = vec4(sqrt(color), 1.0);
}
