// Samples iChannel0 (bind it with --texture iChannel0=FILE or a settings file).
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = fragCoord / iResolution.xy;
  fragColor = vec4(texture(iChannel0, uv * 2.0).rgb, 1.0);
}
