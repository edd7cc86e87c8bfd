// Conformance: dFdx, dFdy and fwidth as 2D Shadertoy shaders use them, to anti-alias edges
// and grid lines by one pixel whatever the zoom.
// Sine-based hash: no.
// A star-shaped distance field with a smooth edge of fwidth's width, a grid whose line width
// comes from the derivatives of the coordinates, and the derivatives themselves in blue, so
// that a neighbour taken on the wrong side of the quad (or the wrong sign) shows.

float star(vec2 p) {
  float angle = atan(p.y, p.x);
  return length(p) - 0.55 - 0.12 * cos(5.0 * angle + 0.4 * iTime);
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
  vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
  float d = star(uv);
  float w = fwidth(d);
  float fill = 1.0 - smoothstep(-w, w, d);

  vec2 cell = uv * 6.0;
  vec2 width = vec2(dFdx(cell.x), dFdy(cell.y));
  vec2 to_line = abs(fract(cell - 0.5) - 0.5) / width;
  float grid = 1.0 - min(min(to_line.x, to_line.y), 1.0);

  float slope = dFdx(d * d) * 40.0 + dFdy(uv.x * uv.y) * 80.0;
  fragColor = vec4(fill, grid, 0.5 + slope, 1.0);
}
