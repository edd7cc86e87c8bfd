void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  fragColor = vec4(undefined_name, 1.0);
}
