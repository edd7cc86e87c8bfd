// Conformance: structs (nested, as parameters and return values), arrays (constructors,
// .length(), dynamic indexing), matrices (mat2/mat3 products, transpose, inverse,
// determinant, outerProduct) and `out`/`inout` parameters. A 2D scene: tiles of rounded
// shapes lit by three moving coloured point lights.
// Sine-based hash: no.

struct Light {
  vec2 position;
  vec3 color;
  float radius;
};

struct Material {
  vec3 albedo;
  float gloss;
};

struct Surface {
  Material material;
  vec2 position;
  float height;  // bump height, gives a normal
};

const int kLightCount = 3;

Light make_light(int index, float time) {
  float phase = float(index) * 2.0943951 + 0.7 * time;  // 120 degrees apart
  vec3[3] colors = vec3[3](vec3(1.0, 0.45, 0.3), vec3(0.3, 1.0, 0.5), vec3(0.35, 0.5, 1.0));
  return Light(vec2(cos(phase), sin(phase)) * 0.9, colors[index], 0.6 + 0.2 * float(index));
}

// 2D homogeneous transform: rotate by `angle`, scale by `scale`, then translate.
mat3 make_transform(float angle, float scale, vec2 offset) {
  float c = cos(angle), s = sin(angle);
  return mat3(scale * c, scale * s, 0.0,
              -scale * s, scale * c, 0.0,
              offset.x, offset.y, 1.0);
}

// Distance to a rounded square in tile space; writes the tile index.
float tile_shape(vec2 p, out ivec2 tile, out vec2 local) {
  vec2 cell = floor(p);
  tile = ivec2(cell);
  local = p - cell - 0.5;
  vec2 q = abs(local) - vec2(0.3);
  return length(max(q, 0.0)) + min(max(q.x, q.y), 0.0) - 0.1;
}

Surface make_surface(vec2 world, vec2 tile_space) {
  ivec2 tile;
  vec2 local;
  float d = tile_shape(tile_space, tile, local);
  Material[4] materials = Material[4](Material(vec3(0.8, 0.2, 0.2), 8.0),
                                      Material(vec3(0.9, 0.8, 0.3), 32.0),
                                      Material(vec3(0.2, 0.6, 0.9), 16.0),
                                      Material(vec3(0.85), 64.0));
  int index = (tile.x + 2 * tile.y) & 3;
  Material m = d < 0.0 ? materials[index] : Material(vec3(0.12, 0.1, 0.14), 4.0);
  float height = d < 0.0 ? sqrt(clamp(-d * 8.0, 0.0, 1.0)) : 0.0;
  return Surface(m, world, height);
}

void accumulate_light(in Surface s, in Light light, in vec3 normal, inout vec3 diffuse,
                      inout vec3 specular) {
  vec3 to_light = vec3(light.position - s.position, 0.35);
  float dist2 = dot(to_light, to_light);
  vec3 l = to_light * inversesqrt(dist2);
  float falloff = light.radius * light.radius / (dist2 + light.radius * light.radius);
  diffuse += light.color * max(dot(normal, l), 0.0) * falloff;
  vec3 h = normalize(l + vec3(0.0, 0.0, 1.0));
  specular += light.color * pow(max(dot(normal, h), 0.0), s.material.gloss) * falloff;
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 world = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  mat3 to_tiles = make_transform(0.25 + 0.05 * iTime, 3.0, vec2(0.5 * iTime, 0.0));
  vec2 tile_space = (to_tiles * vec3(world, 1.0)).xy;
  Surface s = make_surface(world, tile_space);

  // Normal of the height field by central differences, mapped back to world space with
  // the inverse transpose of the linear part (for a similarity this is rotation / scale).
  float e = 0.01;
  float hx = make_surface(world, tile_space + vec2(e, 0.0)).height -
             make_surface(world, tile_space - vec2(e, 0.0)).height;
  float hy = make_surface(world, tile_space + vec2(0.0, e)).height -
             make_surface(world, tile_space - vec2(0.0, e)).height;
  mat2 linear = mat2(to_tiles[0].xy, to_tiles[1].xy);
  mat2 normal_matrix = transpose(inverse(linear)) * sqrt(abs(determinant(linear)));
  vec2 slope = normal_matrix * vec2(hx, hy) / (2.0 * e);
  vec3 normal = normalize(vec3(-0.08 * slope, 1.0));

  vec3 diffuse = vec3(0.05);
  vec3 specular = vec3(0.0);
  Light lights[kLightCount];
  for (int i = 0; i < lights.length(); i++) lights[i] = make_light(i, iTime);
  for (int i = 0; i < kLightCount; i++) accumulate_light(s, lights[i], normal, diffuse, specular);

  mat3 tint = mat3(1.0) + 0.1 * outerProduct(vec3(0.2, 0.1, -0.1), vec3(1.0));
  vec3 color = tint * (s.material.albedo * diffuse + 0.5 * specular);
  fragColor = vec4(sqrt(clamp(color, 0.0, 1.0)), 1.0);
}
