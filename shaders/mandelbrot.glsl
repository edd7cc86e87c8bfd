// Mandelbrot set on the ground plane z = 0 (REFERENCE_IMPL.md §3.1; geometry "plane",
// fov "small"). The texture coordinate is the world hit point (x, y); the colour bands
// come from the "disc" test on |z|^2 mod 4 in the escape loop, kept with its quirks: the
// test uses n before this iteration's increment, and dist/disc are those of the last
// iteration (also for escaped points, whose z stays frozen).
in vec3 hitPosition;
in float hitMask;
in float hitDistance;

out float depth;  // RGBx: RGB + depth (4 channels)

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = hitPosition.xy;
  vec2 p = -1.0 + 2.0 * uv / 640.0;
  float zoom = 0.25 * sin(0.2 * iTime) + 0.75;
  vec2 c = vec2(-0.533516, 0.526141) + zoom * p;

  vec2 z = vec2(0.0);
  float n = 0.0;
  bool disc = false;
  float dist = 0.0;
  // Escape iterations are all logged by the reference (a regular loop, not ray marching).
  #pragma shadetrace loop_class plain
  for (int i = 0; i < 20; i++) {
    float z2 = z.x * z.x + z.y * z.y;
    bool alive = (disc ? -10.0 : 1024.0 - z2) > 0.0;
    if (alive) z = vec2(z.x * z.x - z.y * z.y, 2.0 * z.x * z.y) + c;
    dist = mod(z.x * z.x + z.y * z.y, 4.0);
    disc = dist > 0.6 && dist < 0.6 + 0.1 * sqrt(n);
    n += alive ? 1.0 : 0.0;
  }

  float phase = 6.2831853 * n / 20.0;
  float intensity = sin(3.14159265 * (dist - 0.6) / (0.1 * sqrt(n)));
  vec3 col = intensity * (0.5 + 0.5 * sin(vec3(1.0, 2.0, 3.0) * phase));
  col = disc ? col : vec3(0.0);

  // The reference masks by t >= 0: rays that miss the plane are black.
  fragColor = vec4(hitMask > 0.5 ? col : vec3(0.0), 1.0);
  depth = hitDistance;
}
