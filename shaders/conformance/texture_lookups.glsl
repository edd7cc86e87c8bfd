// Conformance: image textures. texture() (also with a bias), textureLod(..., 0.0),
// textureProj and textureOffset filter bilinearly at level 0 with repeat wrap (across texel
// edges and outside [0, 1], also rotated; the bias is negative, the level stays 0, as it does
// in Mesa's render here, which binds no mip levels), texelFetch reads exact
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
  vec3 projected = textureProj(iChannel0, vec3(uv * 1.3 + 0.1, 0.8 + 0.3 * uv.y)).rgb;
  vec3 offset = textureOffset(iChannel0, uv * 0.9, ivec2(3, -2), -2.0).gbr;
  vec3 biased = texture(iChannel0, uv.yx * 1.1, -1.5).rgb;

  ivec2 table_size = textureSize(iChannel1, 0);
  ivec2 image_size = textureSize(iChannel0, 0);
  ivec2 cell = ivec2(fragCoord) / 8;
  float permuted = texelFetch(iChannel1, ivec2((cell.x + 37 * cell.y) % table_size.x, 0), 0).r;
  vec4 texel = texelFetch(iChannel0, ivec2(fragCoord) % image_size, 0);
  float sizes = float(image_size.x + 2 * image_size.y + table_size.x + 4 * table_size.y) / 1024.0;

  vec3 filtered = uv.y < 0.5 ? mix(wrapped, rotated, 0.5) : mix(projected, uv.x < 0.25 ? offset : biased, 0.5);
  vec3 c = uv.x < 0.5 ? filtered : vec3(permuted, texel.g * texel.a, sizes);
  fragColor = vec4(c, 1.0);
}
