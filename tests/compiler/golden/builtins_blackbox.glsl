// Multi-node built-ins become black-box calls; their inner nodes carry the call index.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec3 n = normalize(vec3(fragCoord, 1.0));
  float s = smoothstep(0.0, 1.0, n.x);
  fragColor = vec4(n, s);
}
