// Conformance: a shader built mostly from preprocessor macros: object-like and
// function-like #defines (nested, multi-argument, used as statements and expressions),
// #undef, #ifdef/#ifndef, #if/#elif/#else with integer expressions and defined(), and a
// line continuation. The picture: a kaleidoscope of glowing rings by repeated rotate-fold.
// Sine-based hash: no.

#define PI 3.14159265
#define TAU (2.0 * PI)
#define ROT(a) mat2(cos(a), sin(a), -sin(a), cos(a))
#define SQ(x) ((x) * (x))
#define SATURATE(x) clamp((x), 0.0, 1.0)
#define RING(p, radius, width) SATURATE(1.0 - abs(length(p) - (radius)) / (width))
#define PALETTE(t, a, b, c, d) ((a) + (b) * cos(TAU * ((c) * (t) + (d))))
#define FOLD(p, k) p = abs(ROT(TAU / float(k)) * (p))
#define FOLDS 6
#define LAYERS (FOLDS - 2)

#ifndef QUALITY
#define QUALITY 2
#endif

#if QUALITY >= 2 && defined(ROT)
#define GLOW_TERMS 3
#elif QUALITY == 1
#define GLOW_TERMS 2
#else
#define GLOW_TERMS 1
#endif

#define DISCARDED_MACRO 1
#undef DISCARDED_MACRO
#ifdef DISCARDED_MACRO
this line is not GLSL and must be skipped by the preprocessor
#endif

#define LAYER_COLOR(i) PALETTE(float(i) / float(LAYERS) + 0.1 * iTime, vec3(0.5), \
                               vec3(0.5), vec3(1.0, 1.0, 0.5), vec3(0.8, 0.9, 0.3))

#if GLOW_TERMS > 1
#define GLOW(d) (0.02 / (0.02 + SQ(d)) + 0.5 * exp(-8.0 * abs(d)))
#else
#define GLOW(d) (0.02 / (0.02 + SQ(d)))
#endif

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 p = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  p *= ROT(0.05 * iTime);
  vec3 color = vec3(0.0);
  float scale = 1.0;
  for (int i = 0; i < LAYERS; i++) {
    FOLD(p, FOLDS);
    p = p * 1.6 - vec2(0.55, 0.35);
    scale *= 1.6;
    float ring = RING(p, 0.4 + 0.1 * float(i), 0.12);
    float d = length(p) / scale;
    color += LAYER_COLOR(i) * (0.6 * ring + 0.08 * GLOW(d * float(GLOW_TERMS)));
  }
  color = SATURATE(color / (1.0 + color));
  fragColor = vec4(sqrt(color), 1.0);
}
