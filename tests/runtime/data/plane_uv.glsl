// Reads the renderer's geometry inputs: a checkerboard on the hit surface.
in float hitMask;
in vec2 hitUV;
in vec3 hitNormal;
in vec3 lightDir;

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 cell = floor(hitUV);
  float checker = mod(cell.x + cell.y, 2.0);
  float shade = max(dot(hitNormal, lightDir), 0.0);
  fragColor = vec4(vec3(checker * shade) * hitMask, 1.0);
}
