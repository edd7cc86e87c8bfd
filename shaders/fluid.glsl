// Fluid (paper Appendix I; a reconstruction, docs/REPRODUCTION.md §27): one step of a 2-D fluid
// on a periodic grid, in the style of Shadertoy's single-pass solvers (the paper adapts
// "Chimera's Breath" by nimitz, whose code its release does not include). A grid simulation
// program (compiler/LANGUAGE.md, "Simulation programs"): each lane is one cell, at fragCoord =
// cell + 0.5; iChannel0 holds the fluid, texel = (velocity.xy, density, vorticity), and
// iChannel1 the dye, texel = (rgb, 1). iTimeDelta is the step in seconds (a fine step is 1/60 s,
// a coarse one 10/60 s) and iTime the time at its start. fragColor is the cell's next fluid
// state and `dye` its next colour: 7 numbers of state, as the paper's.
//
// The step: semi-Lagrangian self-advection, a pressure push down the density gradient,
// viscosity, vorticity confinement and two jets whose path is a fixed function of time (the
// paper's hard-coded external force); the density follows the divergence (a compressible
// fluid, as single-pass solvers are) and the dye is advected by the velocity. Velocities are
// in cells per frame of 1/60 s.

out vec4 dye;

const float kPressure = 0.2;     // velocity change per unit of density gradient and frame
const float kCompression = 0.5;  // density change per unit of divergence and frame
const float kViscosity = 0.12;   // per frame
const float kConfinement = 0.08; // vorticity confinement per frame
const float kStiffFrames = 2.0;  // pressure and viscosity act over at most this many frames a step
const float kMaxSpeed = 2.0;     // cells per frame
const float kDrag = 0.995;       // velocity kept per frame
const float kDensityRelax = 0.995;  // per frame, towards the rest density 1
const float kDyeFade = 0.999;    // per frame
const float kJetRadius = 3.0;    // cells
const float kJetForce = 0.1;     // per frame at a jet's centre
const float kJetDye = 0.35;      // share of a jet's colour a cell at its centre takes per frame

vec4 fluid_at(ivec2 p) {
  ivec2 size = ivec2(iResolution.xy);
  return texelFetch(iChannel0, (p + size) % size, 0);
}

vec2 limit(vec2 v, float max_length) {
  float l = length(v);
  return l > max_length ? v * (max_length / l) : v;
}

// Jet j at time t: where it is (cells), where it blows and what colour it paints.
vec2 jet_centre(float t, float j) {
  vec2 phase = vec2(0.61, 0.83) * t + vec2(1.9, 0.7) * j;
  return iResolution.xy * (vec2(0.5) + vec2(0.3, 0.28) * vec2(cos(phase.x), sin(phase.y)));
}

vec2 jet_direction(float t, float j) {
  float a = 1.1 * t + 3.1 * j;
  return vec2(cos(a), sin(a));
}

vec3 jet_colour(float t, float j) {
  return vec3(0.5) + 0.5 * cos(6.2831853 * (vec3(0.0, 0.33, 0.67) + 0.03 * t + 0.5 * j));
}

// The jet's weight at cell p: a Gaussian of the distance on the torus.
float jet_weight(vec2 p, vec2 centre) {
  vec2 d = p - centre;
  d -= iResolution.xy * floor(d / iResolution.xy + 0.5);
  return exp(-dot(d, d) / (2.0 * kJetRadius * kJetRadius));
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  float frames = iTimeDelta * 60.0;
  float stiff = min(frames, kStiffFrames);
  ivec2 me = ivec2(fragCoord);
  vec4 c = fluid_at(me);
  vec4 e = fluid_at(me + ivec2(1, 0));
  vec4 w = fluid_at(me - ivec2(1, 0));
  vec4 n = fluid_at(me + ivec2(0, 1));
  vec4 s = fluid_at(me - ivec2(0, 1));

  vec2 density_gradient = 0.5 * vec2(e.z - w.z, n.z - s.z);
  float divergence = 0.5 * (e.x - w.x + n.y - s.y);
  vec2 laplacian = e.xy + w.xy + n.xy + s.xy - 4.0 * c.xy;
  // Vorticity confinement: a push across the gradient of |vorticity|, which keeps eddies alive.
  vec2 eta = 0.5 * vec2(abs(e.w) - abs(w.w), abs(n.w) - abs(s.w));
  vec2 confinement = kConfinement * c.w * vec2(eta.y, -eta.x) / (length(eta) + 1e-5);

  vec2 from = (fragCoord - frames * c.xy) / iResolution.xy;
  vec4 advected = textureLod(iChannel0, from, 0.0);
  vec3 dye_advected = textureLod(iChannel1, from, 0.0).rgb;

  vec2 force = vec2(0.0);
  vec3 dye_next = dye_advected * pow(kDyeFade, frames);
  for (int j = 0; j < 2; j++) {
    float weight = jet_weight(fragCoord, jet_centre(iTime, float(j)));
    force += kJetForce * weight * jet_direction(iTime, float(j));
    dye_next = mix(dye_next, jet_colour(iTime, float(j)), min(1.0, frames * kJetDye * weight));
  }

  vec2 velocity = advected.xy - stiff * kPressure * density_gradient + stiff * kViscosity * laplacian +
                  frames * (confinement + force);
  velocity = limit(velocity * pow(kDrag, frames), kMaxSpeed);
  float density = advected.z - stiff * kCompression * divergence;
  density = clamp(1.0 + (density - 1.0) * pow(kDensityRelax, frames), 0.5, 2.0);
  float vorticity = 0.5 * (e.y - w.y - (n.x - s.x));

  fragColor = vec4(velocity, density, vorticity);
  dye = vec4(dye_next, 1.0);
}
