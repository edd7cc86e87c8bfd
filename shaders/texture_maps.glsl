// Appendix G test shader (ours; the reference has none): a branch on whether the camera ray
// hit the ground plane picks one of two textures. Hit: a floor of tiles (iChannel0 =
// textures/tiles.png) lit by the sun and fogged with distance. Miss: a cloudy sky
// (iChannel1 = textures/clouds.png) looked up by the ray's direction. With if-conversion
// both sides are computed everywhere; the branch-emulation option of the trace passes
// zeroes the side not taken, which is what this shader exists to evaluate.
in vec3 hitPosition;
in float hitMask;
in float hitDistance;
in vec3 rayDir;

out float depth;  // RGBx: RGB + depth (4 channels)

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec3 horizon = vec3(0.75, 0.8, 0.85);
  vec3 col;
  if (hitMask > 0.5) {
    vec3 tiles = texture(iChannel0, hitPosition.xy / 16.0).rgb;
    vec3 sun = normalize(vec3(0.3, 0.8, 1.0));
    float grazing = max(dot(-rayDir, vec3(0.0, 0.0, 1.0)), 0.0);
    float shade = 0.35 + 0.65 * sun.z + 0.2 * pow(1.0 - grazing, 5.0);
    float fog = exp(-0.004 * hitDistance);
    col = mix(horizon, tiles * shade, fog);
  } else {
    vec3 d = rayDir;
    vec2 sky = vec2(atan(d.y, d.x) / 6.2831853 + 0.5, clamp(d.z, 0.0, 1.0));
    vec3 clouds = texture(iChannel1, sky * vec2(3.0, 1.5)).rgb;
    float up = pow(clamp(d.z, 0.0, 1.0), 0.6);
    col = mix(horizon, clouds, up);
  }
  fragColor = vec4(col, 1.0);
  depth = hitDistance;
}
