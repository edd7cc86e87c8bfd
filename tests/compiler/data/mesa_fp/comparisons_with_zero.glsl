// Mesa probe (docs/MESA_FP.md): s + t < 0 -> s < -t where the sum is used once.
// Strict differs from llvmpipe: no.
// Per-pixel operands in [1, 2) from an integer hash of the pixel (exact in every driver).
uint st_hash(uint h) { h ^= h >> 16; h *= 0x7feb352du; h ^= h >> 15; h *= 0x846ca68bu; h ^= h >> 16; return h; }
float st_operand(vec2 fc, uint k) {
  uint i = uint(fc.x) + 4096u * uint(fc.y) + 0x10000000u * k;
  return uintBitsToFloat((st_hash(i) & 0x007fffffu) | 0x3f800000u);
}
void mainImage(out vec4 o, in vec2 fc) {
  float a = st_operand(fc, 1u), b = st_operand(fc, 2u), c = st_operand(fc, 3u), d = st_operand(fc, 4u);
  float s = a - 1.5, t = b - 1.5; o = vec4(s + t < 0.0 ? 1.0 : 0.0, 0.0 < s - t ? 1.0 : 0.0, s - t >= 0.0 ? 1.0 : 0.0, s * t < 0.0 ? 1.0 : 0.0);
}
