// Conformance: image textures. texture() and textureLod(..., 0.0) filter bilinearly with
// repeat wrap (across texel edges and outside [0, 1], also rotated), texelFetch reads exact
// texels of an RGB image and of a 256x1 grey one (a permutation table, as noise shaders
// use it), and textureSize gives both sizes. The left half blends the filtered lookups,
// the right half shows the fetched texels and the sizes.
// Textures: iChannel0=shaders/textures/tiles.png iChannel1=shaders/textures/perm256.png
// Sine-based hash: no.

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = fragCoord / iResolution.xy;
  vec3 wrapped = texture(iChannel0, uv * vec2(2.3, 1.7) - vec2(0.37, 0.21)).rgb;
  float t = 0.35 + 0.05 * iTime;
  mat2 rotation = mat2(cos(t), sin(t), -sin(t), cos(t));
  vec3 rotated = textureLod(iChannel0, rotation * (uv - 0.5) * 3.0, 0.0).bgr;

  ivec2 table_size = textureSize(iChannel1, 0);
  ivec2 image_size = textureSize(iChannel0, 0);
  ivec2 cell = ivec2(fragCoord) / 8;
  float permuted = texelFetch(iChannel1, ivec2((cell.x + 37 * cell.y) % table_size.x, 0), 0).r;
  vec4 texel = texelFetch(iChannel0, ivec2(fragCoord) % image_size, 0);
  float sizes = float(image_size.x + 2 * image_size.y + table_size.x + 4 * table_size.y) / 1024.0;

  vec3 c = uv.x < 0.5 ? mix(wrapped, rotated, 0.5) : vec3(permuted, texel.g * texel.a, sizes);
  fragColor = vec4(c, 1.0);
}
