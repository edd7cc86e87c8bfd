#include "apps/lib/image/defocus_blur.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace st {
namespace {

// The released implementation's depth smoothing: bilateralFilter(d = 0, 15, 15).
constexpr double kDepthSigmaColour = 15, kDepthSigmaSpace = 15;

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

void check_plane(std::span<const float> plane, int width, int height, const char* fn,
                 const char* what, size_t planes = 1) {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument(std::string(fn) + ": the image size must be positive (got " +
                                size_text(width, height) + ")");
  const size_t expected = planes * size_t(width) * size_t(height);
  if (plane.size() != expected)
    throw std::invalid_argument(std::string(fn) + ": " + what + " has " +
                                std::to_string(plane.size()) + " values, expected " +
                                std::to_string(expected) + " for " + size_text(width, height));
}

void check_sigma(double sigma, const char* fn, const char* name) {
  if (!(sigma > 0) || !std::isfinite(sigma))
    throw std::invalid_argument(std::string(fn) + ": " + name +
                                " must be positive and finite (got " + std::to_string(sigma) + ")");
}

// Reflect-101 ("dcb|abcd|cba"), folded as often as needed, so a window wider than the image
// still reads inside it; a 1-pixel line reflects onto itself.
int reflect101(int i, int n) {
  if (n == 1) return 0;
  const int period = 2 * (n - 1);
  i %= period;
  if (i < 0) i += period;
  return i < n ? i : period - i;
}

// 2^-u for u >= 0 in plain arithmetic, so that a loop over a row vectorises (std::exp and a
// table lookup do not). u is capped at 120 through its bit pattern (monotonic for u >= 0; a
// float min would not vectorise under -ftrapping-math), which keeps the result a normal float
// (denormals are slow) at a weight no sum here can feel. Then 2^-u = 2^-n 2^f with n = round(u),
// |f| <= 1/2, and 2^f from the degree-6 Taylor series of exp(f ln 2), whose truncation error
// is of the order of float rounding (the next term is (ln 2 / 2)^7 / 7!).
inline float exp2_neg(float u) {
  u = std::bit_cast<float>(std::min(std::bit_cast<int32_t>(u), std::bit_cast<int32_t>(120.0f)));
  const int n = int(u + 0.5f);  // u + 0.5 > 0, so truncation rounds u
  const float f = float(n) - u;
  constexpr double l = 0.69314718055994531;
  float p = float(l * l * l * l * l * l / 720);
  p = p * f + float(l * l * l * l * l / 120);
  p = p * f + float(l * l * l * l / 24);
  p = p * f + float(l * l * l / 6);
  p = p * f + float(l * l / 2);
  p = p * f + float(l);
  p = p * f + 1.0f;
  return p * std::bit_cast<float>(uint32_t(127 - n) << 23);
}

// Pixels per block of the bilateral filter's inner loops. Fixed-size loops over local arrays
// vectorise even at -O2 and leave the compiler no aliasing doubts; so does keeping a block's
// sums side by side in one array (kBlock numerators, then kBlock denominators).
constexpr int kBlock = 16;
constexpr size_t kChunk = 256;  // pixels whose pair weights are held on the stack at a time

// One window offset h = (dx, dy) of the bilateral filter between row a and row b = a + dy,
// over `len` pixels (a multiple of kBlock): va[i] is pixel a_i and vb[i] pixel a_i + h. The
// weight of a pair is symmetric, so it is computed once and added to both ends: w and w d to
// a_i's block sums, w and -w d to b_num[i], b_den[i] (b's sums, indexed like va).
void add_pairs(const float* va, const float* vb, float* a_sums, float* b_num, float* b_den,
               size_t len, float space, float colour2) {
  for (size_t x0 = 0; x0 < len; x0 += kChunk) {
    const size_t n = std::min(kChunk, len - x0);
    float wts[kChunk], wds[kChunk];
    for (size_t b0 = 0; b0 < n; b0 += kBlock) {
      const size_t i0 = x0 + b0;
      float d[kBlock], wt[kBlock];
      float* block = a_sums + 2 * i0;
      for (int l = 0; l < kBlock; ++l) d[l] = vb[i0 + size_t(l)] - va[i0 + size_t(l)];
      for (int l = 0; l < kBlock; ++l) wt[l] = exp2_neg(space + d[l] * d[l] * colour2);
      for (int l = 0; l < kBlock; ++l) block[l] += wt[l] * d[l];
      for (int l = 0; l < kBlock; ++l) block[kBlock + l] += wt[l];
      for (int l = 0; l < kBlock; ++l) wts[b0 + size_t(l)] = wt[l];
      for (int l = 0; l < kBlock; ++l) wds[b0 + size_t(l)] = wt[l] * d[l];
    }
    for (size_t b0 = 0; b0 < n; b0 += kBlock) {
      const size_t i0 = x0 + b0;
      float t[kBlock];
      for (int l = 0; l < kBlock; ++l) t[l] = b_num[i0 + size_t(l)] - wds[b0 + size_t(l)];
      for (int l = 0; l < kBlock; ++l) b_num[i0 + size_t(l)] = t[l];
      for (int l = 0; l < kBlock; ++l) t[l] = b_den[i0 + size_t(l)] + wts[b0 + size_t(l)];
      for (int l = 0; l < kBlock; ++l) b_den[i0 + size_t(l)] = t[l];
    }
  }
}

}  // namespace

double opencv_gaussian_sigma(int ksize) { return 0.3 * ((ksize - 1) * 0.5 - 1) + 0.8; }

std::array<double, 6> defocus_stack_sigmas() {
  std::array<double, 6> s{};
  for (size_t i = 0; i < kDefocusKernelSizes.size(); ++i)
    s[i + 1] = opencv_gaussian_sigma(kDefocusKernelSizes[i]);
  return s;
}

std::vector<float> gaussian_kernel(int ksize, double sigma) {
  if (ksize < 1 || ksize % 2 == 0)
    throw std::invalid_argument("gaussian_kernel: ksize must be odd and positive (got " +
                                std::to_string(ksize) + ")");
  check_sigma(sigma, "gaussian_kernel", "sigma");
  const int r = ksize / 2;
  std::vector<double> w(static_cast<size_t>(ksize));
  double sum = 0;
  for (int i = 0; i < ksize; ++i)
    sum += w[size_t(i)] = std::exp(-double(i - r) * (i - r) / (2 * sigma * sigma));
  std::vector<float> k(static_cast<size_t>(ksize));
  for (int i = 0; i < ksize; ++i) k[size_t(i)] = float(w[size_t(i)] / sum);
  return k;
}

std::vector<float> opencv_default_kernel(int ksize) {
  switch (ksize) {
    case 1: return {1.0f};
    case 3: return {0.25f, 0.5f, 0.25f};
    case 5: return {0.0625f, 0.25f, 0.375f, 0.25f, 0.0625f};
    case 7: return {0.03125f, 0.109375f, 0.21875f, 0.28125f, 0.21875f, 0.109375f, 0.03125f};
    default: return gaussian_kernel(ksize, opencv_gaussian_sigma(ksize));
  }
}

std::vector<float> gaussian_blur(std::span<const float> plane, int width, int height, int ksize,
                                 double sigma) {
  check_plane(plane, width, height, "gaussian_blur", "the plane");
  return separable_blur(plane, width, height, gaussian_kernel(ksize, sigma));
}

std::vector<float> separable_blur(std::span<const float> plane, int width, int height,
                                  const std::vector<float>& k) {
  check_plane(plane, width, height, "separable_blur", "the plane");
  if (k.size() % 2 == 0)
    throw std::invalid_argument("separable_blur: the kernel needs an odd number of taps (got " +
                                std::to_string(k.size()) + ")");
  const int ksize = int(k.size());
  const int r = ksize / 2;
  const size_t w = size_t(width);
  std::vector<float> tmp(w * size_t(height)), out(w * size_t(height));
  // Horizontal pass through a reflect-padded copy of each row, then a vertical pass that adds
  // whole weighted rows: both inner loops run along a row.
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& rows) {
    std::vector<float> padded(w + 2 * size_t(r));
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const float* src = plane.data() + size_t(y) * w;
      for (int i = 0; i < width + 2 * r; ++i) padded[size_t(i)] = src[reflect101(i - r, width)];
      float* dst = tmp.data() + size_t(y) * w;
      std::fill(dst, dst + w, 0.0f);
      for (int i = 0; i < ksize; ++i) {
        const float ki = k[size_t(i)];
        const float* s = padded.data() + i;
        for (size_t x = 0; x < w; ++x) dst[x] += ki * s[x];
      }
    }
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      float* dst = out.data() + size_t(y) * w;
      std::fill(dst, dst + w, 0.0f);
      for (int i = 0; i < ksize; ++i) {
        const float ki = k[size_t(i)];
        const float* s = tmp.data() + size_t(reflect101(y + i - r, height)) * w;
        for (size_t x = 0; x < w; ++x) dst[x] += ki * s[x];
      }
    }
  });
  return out;
}

int bilateral_radius(double sigma_space) {
  // nearbyint rounds halves to even under the default rounding mode, as cvRound does.
  return std::max(1, int(std::nearbyint(1.5 * sigma_space)));
}

std::vector<float> bilateral_filter(std::span<const float> plane, int width, int height,
                                    double sigma_colour, double sigma_space) {
  const char* fn = "bilateral_filter";
  check_plane(plane, width, height, fn, "the plane");
  check_sigma(sigma_colour, fn, "sigma_colour");
  check_sigma(sigma_space, fn, "sigma_space");
  for (size_t i = 0; i < plane.size(); ++i)
    if (!std::isfinite(plane[i]))
      throw std::invalid_argument(std::string(fn) + ": non-finite value at pixel (" +
                                  std::to_string(i % size_t(width)) + ", " +
                                  std::to_string(i / size_t(width)) + ")");
  const auto [lo, hi] = std::minmax_element(plane.begin(), plane.end());
  if (double(*hi) - double(*lo) < FLT_EPSILON) return {plane.begin(), plane.end()};

  const int r = bilateral_radius(sigma_space);
  const size_t w = size_t(width);
  // out(p) = v(p) + sum_o w(o) (v(p+o) - v(p)) / sum_o w(o) over window offsets o, reading
  // reflected values outside. A sum of differences keeps the rounding error on the scale of
  // sigma_colour, not of the values (depths can be large). w(o) between p and q = p + o equals
  // w(-o) between q and p, so only the half window H (dy > 0, or dy = 0 and dx > 0) is walked,
  // from every "a" pixel a within r of the image (a reflected one included) to b = a + h, and
  // each weight is added to a's sums and to b's: a real pixel p thus gets its term for h from
  // a = p and its term for -h from b = p. Pairs of two outside pixels are skipped by row, and
  // sums of outside pixels are dropped.
  const size_t wa = (w + 2 * size_t(r) + kBlock - 1) / kBlock * kBlock;  // a columns -r .. -r+wa-1
  const size_t pwid = wa + 2 * size_t(r);  // padded columns -2r .. wa-1 (a + h reaches both ends)
  std::vector<float> padded(pwid * (size_t(height) + 2 * size_t(r)));  // rows -r .. h+r-1
  for (int y = 0; y < height + 2 * r; ++y) {
    const float* src = plane.data() + size_t(reflect101(y - r, height)) * w;
    for (size_t x = 0; x < pwid; ++x)
      padded[size_t(y) * pwid + x] = src[reflect101(int(x) - 2 * r, width)];
  }
  // Row dy of the circular window spans dx in [-half[dy], half[dy]].
  std::vector<int> half(static_cast<size_t>(r + 1));
  for (int dy = 0; dy <= r; ++dy) {
    int m = 0;
    while ((m + 1) * (m + 1) + dy * dy <= r * r) ++m;
    half[size_t(dy)] = m;
  }
  // Both Gaussians fold into one 2^-u, u = (dx^2 + dy^2) space2 + d^2 colour2.
  const double log2e = 1.4426950408889634;
  const float space2 = float(log2e * 0.5 / (sigma_space * sigma_space));
  const float colour2 = float(log2e * 0.5 / (sigma_colour * sigma_colour));

  // a rows -r .. h-1 go in bands of fixed height (so the result does not depend on the thread
  // count). a's sums (block-interleaved) are shared, as each a row is one band's; b's sums,
  // which reach r rows past the band, are the band's own and are added up afterwards in band
  // order.
  constexpr int kBand = 32;
  const int bands = (height + r + kBand - 1) / kBand;
  const size_t bw = wa + 2 * size_t(r);  // b columns -2r .. wa-r-1
  std::vector<float> a_sums(2 * wa * (size_t(height) + size_t(r)), 0.0f);
  std::vector<std::vector<float>> b_sums(static_cast<size_t>(bands));
  tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& ks) {
    for (int k = ks.begin(); k != ks.end(); ++k) {
      const int y0 = -r + k * kBand, y1 = std::min(y0 + kBand, height);
      std::vector<float>& bs = b_sums[size_t(k)];
      bs.assign(2 * bw * size_t(y1 - y0 + r), 0.0f);
      for (int ya = y0; ya < y1; ++ya)
        for (int dy = 0; dy <= r; ++dy) {
          const int yb = ya + dy;
          if (ya < 0 && (yb < 0 || yb >= height)) continue;  // both rows outside
          const float* va = padded.data() + size_t(ya + r) * pwid + size_t(r);
          float* as = a_sums.data() + size_t(ya + r) * 2 * wa;
          float* b_row = bs.data() + size_t(yb - y0) * 2 * bw;
          const int m = half[size_t(dy)];
          for (int dx = dy == 0 ? 1 : -m; dx <= m; ++dx) {
            const float* vb = padded.data() + size_t(yb + r) * pwid + size_t(r + dx);
            float* b_num = b_row + size_t(r + dx);
            const float space = float(dx * dx + dy * dy) * space2;
            add_pairs(va, vb, as, b_num, b_num + bw, wa, space, colour2);
          }
        }
    }
  });

  std::vector<float> out(w * size_t(height));
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& rows) {
    std::vector<float> num(w), den(w);
    for (int y = rows.begin(); y != rows.end(); ++y) {
      const float* as = a_sums.data() + size_t(y + r) * 2 * wa;
      for (size_t x = 0; x < w; ++x) {
        const size_t i = x + size_t(r), block = i / kBlock * kBlock, lane = i % kBlock;
        num[x] = as[2 * block + lane];
        den[x] = 1.0f + as[2 * block + kBlock + lane];  // the centre's own weight
      }
      for (int k = 0; k < bands; ++k) {
        const int y0 = -r + k * kBand, y1 = std::min(y0 + kBand, height);
        if (y < y0 || y >= y1 + r) continue;
        const float* b_row = b_sums[size_t(k)].data() + size_t(y - y0) * 2 * bw + 2 * size_t(r);
        for (size_t x = 0; x < w; ++x) num[x] += b_row[x], den[x] += b_row[bw + x];
      }
      const float* v = padded.data() + size_t(y + r) * pwid + 2 * size_t(r);
      float* dst = out.data() + size_t(y) * w;
      for (size_t x = 0; x < w; ++x) dst[x] = v[x] + num[x] / den[x];
    }
  });
  return out;
}

std::vector<float> defocus_sigma_map(std::span<const float> ray_t, int width, int height) {
  check_plane(ray_t, width, height, "defocus_sigma_map", "ray_t");
  const size_t n = ray_t.size();
  auto hit = [](float t) { return std::isfinite(t) && t > 0; };
  float far = 0;
  bool any = false;
  for (float t : ray_t)
    if (hit(t)) far = any ? std::max(far, t) : t, any = true;
  std::vector<float> sigma(n, 0.0f);
  if (!any) return sigma;
  std::vector<float> depth(n);
  for (size_t i = 0; i < n; ++i) depth[i] = hit(ray_t[i]) ? ray_t[i] : far;
  const std::vector<float> smooth =
      bilateral_filter(depth, width, height, kDepthSigmaColour, kDepthSigmaSpace);
  const auto [lo_it, hi_it] = std::minmax_element(smooth.begin(), smooth.end());
  const double lo = *lo_it, hi = *hi_it;
  if (!(hi > lo)) return sigma;
  const double max_sigma = defocus_stack_sigmas().back();
  for (size_t i = 0; i < n; ++i) {
    const double d = (double(smooth[i]) - lo) / (hi - lo);
    // Clamped above too so that the farthest pixel lands exactly on the last stack level.
    sigma[i] = float(max_sigma * std::clamp(1.2 * d - 0.2, 0.0, 1.0));
  }
  return sigma;
}

std::vector<float> defocus_blur(const RgbView& image, std::span<const float> sigma_map) {
  const char* fn = "defocus_blur";
  check_plane(image.data, image.width, image.height, fn, "the image", 3);
  check_plane(sigma_map, image.width, image.height, fn, "the sigma map");
  const std::array<double, 6> sigmas = defocus_stack_sigmas();
  std::array<float, 6> level{};
  for (size_t i = 0; i < level.size(); ++i) level[i] = float(sigmas[i]);
  float top = 0;
  for (size_t i = 0; i < sigma_map.size(); ++i) {
    if (!(sigma_map[i] >= 0))
      throw std::invalid_argument(std::string(fn) + ": sigma map value " +
                                  std::to_string(sigma_map[i]) + " at pixel (" +
                                  std::to_string(i % size_t(image.width)) + ", " +
                                  std::to_string(i / size_t(image.width)) + ") is not >= 0");
    top = std::max(top, sigma_map[i]);
  }
  // Only the levels some pixel reads are blurred: with an all-zero map this is a copy.
  size_t needed = 0;
  while (needed + 1 < level.size() && level[needed] < top) ++needed;

  const size_t n = size_t(image.width) * size_t(image.height);
  std::vector<std::vector<float>> stack(needed + 1);  // stack[l]: 3 planes, level l >= 1
  std::vector<std::vector<float>> kernels;
  for (int ksize : kDefocusKernelSizes) kernels.push_back(opencv_default_kernel(ksize));
  for (size_t l = 1; l <= needed; ++l) {
    stack[l].resize(3 * n);
    for (size_t c = 0; c < 3; ++c) {
      const std::vector<float> b = separable_blur(image.data.subspan(c * n, n), image.width,
                                                  image.height, kernels[l - 1]);
      std::copy(b.begin(), b.end(), stack[l].begin() + std::ptrdiff_t(c * n));
    }
  }
  auto plane_of = [&](size_t l) { return l == 0 ? image.data.data() : stack[l].data(); };

  std::vector<float> out(3 * n);
  for (size_t i = 0; i < n; ++i) {
    const float s = sigma_map[i];
    size_t l = 0;
    while (l + 1 < level.size() && level[l + 1] <= s) ++l;
    const float* a = plane_of(l);
    if (l + 1 == level.size() || s == level[l]) {
      for (size_t c = 0; c < 3; ++c) out[c * n + i] = a[c * n + i];
      continue;
    }
    const float* b = plane_of(l + 1);
    const float t = (s - level[l]) / (level[l + 1] - level[l]);
    for (size_t c = 0; c < 3; ++c) out[c * n + i] = (1 - t) * a[c * n + i] + t * b[c * n + i];
  }
  return out;
}

std::vector<float> defocus_blur_from_ray_t(const RgbView& image, std::span<const float> ray_t) {
  check_plane(image.data, image.width, image.height, "defocus_blur_from_ray_t", "the image", 3);
  return defocus_blur(image, defocus_sigma_map(ray_t, image.width, image.height));
}

}  // namespace st
