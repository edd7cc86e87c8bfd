// texture() is a black box of four Texture nodes.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec4 c = texture(iChannel1, fragCoord / iResolution.xy);
  fragColor = c.bgra;
}
