#include "runtime/whitening.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "runtime/temp_file.h"

namespace st {
namespace {

bool is_finite(float v) { return std::fabs(v) <= FLT_MAX; }  // false for NaN and ±Inf

struct ChannelState {
  std::vector<float> reservoir;
  float min = std::numeric_limits<float>::infinity();
  float max = -std::numeric_limits<float>::infinity();
  std::vector<float> distinct;  // up to discrete_limit + 1 distinct finite values
  bool many_values = false;     // more than discrete_limit distinct values seen
};

// Nearest-rank percentile on a sorted sample: sorted[⌊q(n−1)⌋].
float percentile_of_sorted(const std::vector<float>& sorted, double q) {
  const size_t i = static_cast<size_t>(std::floor(q * static_cast<double>(sorted.size() - 1)));
  return sorted[std::min(i, sorted.size() - 1)];
}

ChannelWhitening channel_parameters(const ChannelState& s, const WhiteningOptions& o) {
  ChannelWhitening w;
  w.nan_value = o.nan_to_zero ? 0.0f : -1.0f;
  if (!(s.min <= s.max)) return w;  // no finite value seen: identity around 0
  w.discrete = !s.many_values;
  double lo, hi;
  if (w.discrete) {
    lo = s.min, hi = s.max;
  } else {
    std::vector<float> sorted;
    sorted.reserve(s.reservoir.size());
    for (float v : s.reservoir)
      if (is_finite(v)) sorted.push_back(v);
    if (sorted.empty()) sorted = {s.min, s.max};
    std::sort(sorted.begin(), sorted.end());
    const double p0 = percentile_of_sorted(sorted, o.percentile / 100.0);
    const double p1 = percentile_of_sorted(sorted, 1.0 - o.percentile / 100.0);
    const double width = p1 - p0;
    lo = p0 - o.gamma * width;
    hi = p1 + o.gamma * width;
    if (o.clip_to_observed) {
      lo = std::max(lo, double(s.min)), hi = std::min(hi, double(s.max));
      if (width == 0 && o.released_edge_cases) lo = s.min, hi = s.max;  // equal percentiles: the observed range
    }
  }
  w.lo = static_cast<float>(lo);
  w.hi = static_cast<float>(hi);
  const double range = hi - lo;
  if (range > 0 && std::isfinite(range) && 2.0 / range > 0) {
    w.scale = static_cast<float>(2.0 / range);
    w.bias = static_cast<float>(-1.0 - lo * (2.0 / range));
  } else if (o.clip_to_observed && o.released_edge_cases) {
    // As released, z = 2·(x − lo)·1 − 1: a constant channel maps to −1 (behind a bias-free
    // first layer it is that layer's bias).
    w.scale = 2.0f;
    w.bias = static_cast<float>(-1.0 - 2.0 * lo);
  } else {
    // A constant (or numerically empty) range: keep unit scale, the value maps to 0.
    w.scale = 1.0f;
    w.bias = static_cast<float>(-(lo + hi) / 2);
  }
  return w;
}

// One thread's block of the in-place mapping; written as plain selects so that GCC
// vectorises it (no -ffast-math: the NaN test must stay).
void whiten_range(const float* in, float* out, size_t n, float scale, float bias, float nan_value, float c) {
  for (size_t i = 0; i < n; ++i) {
    const float x = in[i];
    float z = x * scale + bias;
    z = z < -c ? -c : z;
    z = z > c ? c : z;
    out[i] = x != x ? nan_value : z;
  }
}

// Min and max of the finite values, folded into lo/hi. Written with GCC vector types:
// without -ffast-math the compiler will not vectorise a float min/max reduction itself.
void finite_min_max(const float* p, size_t n, float& lo, float& hi) {
  using f8 = float __attribute__((vector_size(32)));
  using i8 = int32_t __attribute__((vector_size(32)));
  constexpr float inf = std::numeric_limits<float>::infinity();
  const f8 pos_inf = f8{} + inf, neg_inf = f8{} - inf, largest = f8{} + FLT_MAX;
  f8 l = f8{} + lo, h = f8{} + hi;
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    f8 v;
    std::memcpy(&v, p + i, sizeof v);
    const f8 magnitude = reinterpret_cast<f8>(reinterpret_cast<i8>(v) & 0x7fffffff);
    const i8 finite = magnitude <= largest;  // false for NaN and ±Inf
    const f8 for_min = finite ? v : pos_inf, for_max = finite ? v : neg_inf;
    l = for_min < l ? for_min : l;
    h = for_max > h ? for_max : h;
  }
  for (int j = 0; j < 8; ++j) lo = std::min(lo, l[j]), hi = std::max(hi, h[j]);
  for (; i < n; ++i)
    if (is_finite(p[i])) lo = std::min(lo, p[i]), hi = std::max(hi, p[i]);
}

uint64_t fnv1a(std::string_view s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : s) h = (h ^ ch) * 1099511628211ull;
  return h;
}

std::string hex_float(float v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", static_cast<double>(v));
  return buf;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Applying

float WhiteningStats::apply(size_t channel, float x) const {
  const ChannelWhitening& w = channels.at(channel);
  float v = x;
  whiten_range(&v, &v, 1, w.scale, w.bias, w.nan_value, options.output_clamp);
  return v;
}

PlaneTransform whitening_transform(const WhiteningStats& stats, size_t channel) {
  const ChannelWhitening& w = stats.channels.at(channel);
  return {w.scale, w.bias, stats.options.output_clamp, w.nan_value};
}

void whiten_planes(const WhiteningStats& stats, std::span<float* const> planes, size_t count) {
  std::vector<const float*> sources(planes.begin(), planes.end());
  whiten_planes_into(stats, sources, planes, count);
}

void whiten_planes_into(const WhiteningStats& stats, std::span<const float* const> sources,
                        std::span<float* const> destinations, size_t count) {
  if (sources.size() != stats.size() || destinations.size() != stats.size())
    throw std::invalid_argument("whitening statistics have " + std::to_string(stats.size()) + " channels, got " +
                                std::to_string(sources.size()) + " source and " + std::to_string(destinations.size()) +
                                " destination planes");
  // Blocks of 16K floats (64 KB) keep a block in L2 and give TBB enough pieces to balance.
  constexpr size_t kBlock = 16384;
  const size_t blocks_per_plane = (count + kBlock - 1) / kBlock;
  const float c = stats.options.output_clamp;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, sources.size() * blocks_per_plane), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t b = r.begin(); b != r.end(); ++b) {
      const size_t plane = b / blocks_per_plane, start = (b % blocks_per_plane) * kBlock;
      if (!sources[plane] || !destinations[plane]) continue;
      const ChannelWhitening& w = stats.channels[plane];
      whiten_range(sources[plane] + start, destinations[plane] + start, std::min(kBlock, count - start), w.scale,
                   w.bias, w.nan_value, c);
    }
  });
}

// ---------------------------------------------------------------------------------------
// Accumulating

struct WhiteningAccumulator::Impl {
  WhiteningOptions options;
  std::vector<ChannelState> channels;
  size_t seen = 0;
  // Algorithm L reservoir sampling, shared by all channels: which sample replaces which slot
  // does not depend on the values, so one decision stream serves every channel (and every
  // shard of a sharded accumulation).
  std::mt19937_64 rng;
  double w = 0;
  size_t next = 0;
  // Per slot: whether it holds the value of the last sample chosen for it (false when a
  // skipped tile, which another shard adds, wrote it last).
  std::vector<uint8_t> held;

  double uniform() { return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53; }
  void advance() {
    const double r = static_cast<double>(options.reservoir_size);
    w *= std::exp(std::log(uniform()) / r);
    const double skip = std::floor(std::log(uniform()) / std::log1p(-w));
    next += 1 + static_cast<size_t>(std::min(skip, 1e18));
  }
  // The reservoir writes of the next `count` samples: (position among them, slot).
  std::vector<std::pair<uint32_t, uint32_t>> decide_writes(size_t count);
};

std::vector<std::pair<uint32_t, uint32_t>> WhiteningAccumulator::Impl::decide_writes(size_t count) {
  const size_t R = options.reservoir_size;
  std::vector<std::pair<uint32_t, uint32_t>> writes;
  for (size_t i = 0; i < count; ++i) {
    const size_t n = seen + i;
    if (n < R) {
      writes.emplace_back(static_cast<uint32_t>(i), static_cast<uint32_t>(n));
      if (n + 1 == R) {
        w = std::exp(std::log(uniform()) / static_cast<double>(R));
        next = R - 1;
        advance();
      }
    } else if (n == next) {
      writes.emplace_back(static_cast<uint32_t>(i), static_cast<uint32_t>(rng() % R));
      advance();
    } else if (next >= seen + count) {
      break;  // nothing more to write among these samples
    } else {
      i = next - seen - 1;  // jump to the next chosen sample
    }
  }
  const size_t filled = std::min(R, seen + count);
  if (held.size() < filled) held.resize(filled, 0);
  return writes;
}

WhiteningAccumulator::WhiteningAccumulator(size_t channels, const WhiteningOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (options.reservoir_size == 0) throw std::invalid_argument("whitening reservoir size must be positive");
  if (!(options.percentile >= 0 && options.percentile < 50))
    throw std::invalid_argument("whitening percentile must be in [0, 50)");
  impl_->options = options;
  impl_->channels.resize(channels);
  impl_->rng.seed(options.seed);
}
WhiteningAccumulator::~WhiteningAccumulator() = default;
WhiteningAccumulator::WhiteningAccumulator(WhiteningAccumulator&&) noexcept = default;
WhiteningAccumulator& WhiteningAccumulator::operator=(WhiteningAccumulator&&) noexcept = default;

size_t WhiteningAccumulator::values_per_channel() const { return impl_->seen; }

void WhiteningAccumulator::add(const std::vector<const float*>& planes, size_t count) {
  Impl& m = *impl_;
  if (planes.size() != m.channels.size())
    throw std::invalid_argument("whitening accumulator has " + std::to_string(m.channels.size()) + " channels, got " +
                                std::to_string(planes.size()) + " planes");
  const size_t R = m.options.reservoir_size;
  const auto writes = m.decide_writes(count);
  for (const auto& [pos, slot] : writes) m.held[slot] = 1;
  const int limit = m.options.discrete_limit;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, m.channels.size()), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t c = r.begin(); c != r.end(); ++c) {
      ChannelState& s = m.channels[c];
      const float* p = planes[c];
      finite_min_max(p, count, s.min, s.max);
      if (!s.many_values) {
        for (size_t i = 0; i < count && !s.many_values; ++i) {
          const float v = p[i];
          if (!is_finite(v) || std::find(s.distinct.begin(), s.distinct.end(), v) != s.distinct.end()) continue;
          s.distinct.push_back(v);
          if (static_cast<int>(s.distinct.size()) > limit) s.many_values = true;
        }
      }
      if (s.reservoir.size() < std::min(R, m.seen + count)) s.reservoir.resize(std::min(R, m.seen + count));
      for (const auto& [pos, slot] : writes) s.reservoir[slot] = p[pos];
    }
  });
  m.seen += count;
}

void WhiteningAccumulator::skip(size_t count) {
  Impl& m = *impl_;
  for (const auto& [pos, slot] : m.decide_writes(count)) m.held[slot] = 0;
  for (ChannelState& s : m.channels)
    if (s.reservoir.size() < m.held.size()) s.reservoir.resize(m.held.size(), std::numeric_limits<float>::quiet_NaN());
  m.seen += count;
}

// A shard's state, for merge: a header of what must agree, then the slots held, then per
// channel its extremes, distinct values and reservoir. Native byte order: the shards of
// one run are processes of one program on one cluster.
namespace {

constexpr char kShardMagic[8] = {'s', 't', 'w', 's', 'h', 'r', 'd', '1'};

struct ShardHeader {
  char magic[8];
  uint64_t channels, seen, reservoir_size, seed;
  int64_t discrete_limit;
  uint64_t slots;
};

class ShardWriter {
 public:
  template <class T>
  void put(const T& value) { bytes_.append(reinterpret_cast<const char*>(&value), sizeof value); }
  template <class T>
  void put_vector(const std::vector<T>& values) {
    put(uint64_t(values.size()));
    bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ShardReader {
 public:
  explicit ShardReader(std::string_view bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    T value;
    std::memcpy(&value, take(sizeof value), sizeof value);
    return value;
  }
  template <class T>
  std::vector<T> get_vector(size_t most) {
    const auto n = get<uint64_t>();
    if (n > most) throw std::invalid_argument("whitening shard: a list longer than its header allows");
    std::vector<T> values(n);
    if (n) std::memcpy(values.data(), take(n * sizeof(T)), n * sizeof(T));
    return values;
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  const char* take(size_t n) {
    if (bytes_.size() - at_ < n) throw std::invalid_argument("whitening shard: truncated");
    const char* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  std::string_view bytes_;
  size_t at_ = 0;
};

}  // namespace

std::string WhiteningAccumulator::serialize() const {
  const Impl& m = *impl_;
  ShardHeader h{};
  std::memcpy(h.magic, kShardMagic, sizeof h.magic);
  h.channels = m.channels.size(), h.seen = m.seen, h.reservoir_size = m.options.reservoir_size;
  h.seed = m.options.seed, h.discrete_limit = m.options.discrete_limit, h.slots = m.held.size();
  ShardWriter out;
  out.put(h);
  out.put_vector(m.held);
  for (const ChannelState& s : m.channels) {
    out.put(s.min), out.put(s.max), out.put(uint8_t(s.many_values));
    out.put_vector(s.distinct);
    out.put_vector(s.reservoir);
  }
  return out.take();
}

void WhiteningAccumulator::merge(std::string_view shard) {
  Impl& m = *impl_;
  ShardReader in(shard);
  const auto h = in.get<ShardHeader>();
  if (std::memcmp(h.magic, kShardMagic, sizeof h.magic) != 0)
    throw std::invalid_argument("whitening shard: not a serialized accumulator");
  if (h.channels != m.channels.size() || h.seen != m.seen || h.reservoir_size != m.options.reservoir_size ||
      h.seed != m.options.seed || h.discrete_limit != m.options.discrete_limit || h.slots != m.held.size())
    throw std::invalid_argument("whitening shard: made with other options or over another sequence of tiles");
  // Read and check all of it first: a refused shard leaves this accumulator as it was.
  const auto held = in.get_vector<uint8_t>(m.held.size());
  if (held.size() != m.held.size()) throw std::invalid_argument("whitening shard: slot count differs");
  for (size_t slot = 0; slot < held.size(); ++slot)
    if (held[slot] && m.held[slot]) throw std::invalid_argument("whitening shard: two shards added the same tile");
  struct Channel {
    float min, max;
    bool many_values;
    std::vector<float> distinct, reservoir;
  };
  std::vector<Channel> channels(m.channels.size());
  const size_t limit = size_t(m.options.discrete_limit);
  for (Channel& c : channels) {
    c.min = in.get<float>(), c.max = in.get<float>(), c.many_values = in.get<uint8_t>() != 0;
    c.distinct = in.get_vector<float>(limit + 1);
    c.reservoir = in.get_vector<float>(m.options.reservoir_size);
    if (c.reservoir.size() != held.size()) throw std::invalid_argument("whitening shard: reservoir size differs");
  }
  if (!in.done()) throw std::invalid_argument("whitening shard: trailing bytes");

  for (size_t i = 0; i < channels.size(); ++i) {
    ChannelState& s = m.channels[i];
    const Channel& c = channels[i];
    s.min = std::min(s.min, c.min), s.max = std::max(s.max, c.max);
    s.many_values = s.many_values || c.many_values;
    for (size_t k = 0; k < c.distinct.size() && !s.many_values; ++k) {
      if (std::find(s.distinct.begin(), s.distinct.end(), c.distinct[k]) != s.distinct.end()) continue;
      s.distinct.push_back(c.distinct[k]);
      if (s.distinct.size() > limit) s.many_values = true;
    }
    if (s.reservoir.size() < held.size()) s.reservoir.resize(held.size());
    for (size_t slot = 0; slot < held.size(); ++slot)
      if (held[slot]) s.reservoir[slot] = c.reservoir[slot];
  }
  for (size_t slot = 0; slot < held.size(); ++slot) m.held[slot] |= held[slot];
}

WhiteningStats WhiteningAccumulator::finish() const {
  if (std::find(impl_->held.begin(), impl_->held.end(), uint8_t{0}) != impl_->held.end())
    throw std::logic_error("whitening statistics of a sharded accumulation before every shard was merged");
  WhiteningStats stats;
  stats.options = impl_->options;
  stats.channels.resize(impl_->channels.size());
  tbb::parallel_for(size_t{0}, impl_->channels.size(), [&](size_t c) {
    stats.channels[c] = channel_parameters(impl_->channels[c], impl_->options);
  });
  return stats;
}

WhiteningStats compute_whitening(const std::vector<const float*>& channel_planes, size_t count_per_plane,
                                 const WhiteningOptions& options) {
  WhiteningAccumulator acc(channel_planes.size(), options);
  acc.add(channel_planes, count_per_plane);
  return acc.finish();
}

// ---------------------------------------------------------------------------------------
// The statistics file: text, one channel a line, floats in hexadecimal (exact), ending in
// an FNV-1a checksum of everything before the checksum line.

void WhiteningStats::save(const std::string& path) const {
  if (tag.find('\n') != std::string::npos) throw std::runtime_error(path + ": whitening tag must be one line");
  std::ostringstream os;
  os << "shadetrace-whitening " << kVersion << '\n'
     << "tag " << tag << '\n'
     << "channels " << channels.size() << '\n'
     << "options percentile " << hex_float(static_cast<float>(options.percentile)) << " gamma "
     << hex_float(static_cast<float>(options.gamma)) << " discrete_limit " << options.discrete_limit << " output_clamp "
     << hex_float(options.output_clamp) << " clip_to_observed " << options.clip_to_observed << " nan_to_zero "
     << options.nan_to_zero << '\n';
  for (size_t c = 0; c < channels.size(); ++c) {
    const ChannelWhitening& w = channels[c];
    os << c << ' ' << hex_float(w.lo) << ' ' << hex_float(w.hi) << ' ' << hex_float(w.scale) << ' ' << hex_float(w.bias)
       << ' ' << hex_float(w.nan_value) << ' ' << (w.discrete ? 1 : 0) << '\n';
  }
  std::string body = os.str();
  char sum[40];
  std::snprintf(sum, sizeof sum, "checksum %016llx\n", static_cast<unsigned long long>(fnv1a(body)));
  body += sum;

  const std::string tmp = temporary_sibling(path).string();
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write whitening statistics");
    out << body;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": cannot write whitening statistics");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write whitening statistics (rename failed)");
  }
}

WhiteningStats WhiteningStats::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read whitening statistics");
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  auto fail = [&](const std::string& why) -> void {
    throw std::runtime_error(path + ": corrupt whitening statistics (" + why + ")");
  };

  // Check the version first, so that a future format gets a clear message, not "corrupt".
  const std::string magic = "shadetrace-whitening ";
  if (text.compare(0, magic.size(), magic) != 0) fail("not a whitening statistics file");
  {
    int version = 0;
    if (std::sscanf(text.c_str() + magic.size(), "%d", &version) != 1) fail("no version");
    if (version != kVersion)
      throw std::runtime_error(path + ": whitening statistics version " + std::to_string(version) + ", expected " +
                               std::to_string(kVersion));
  }
  const size_t sum_at = text.rfind("checksum ");
  if (sum_at == std::string::npos || (sum_at > 0 && text[sum_at - 1] != '\n')) fail("no checksum");
  unsigned long long stored = 0;
  if (std::sscanf(text.c_str() + sum_at, "checksum %16llx", &stored) != 1) fail("bad checksum line");
  if (stored != fnv1a(std::string_view(text).substr(0, sum_at))) fail("checksum mismatch");

  std::istringstream is(text.substr(0, sum_at));
  std::string line, word;
  WhiteningStats s;
  std::getline(is, line);  // magic + version, checked above
  if (!std::getline(is, line) || line.rfind("tag ", 0) != 0) fail("missing tag line");
  s.tag = line.substr(4);
  size_t n = 0;
  if (!std::getline(is, line) || std::sscanf(line.c_str(), "channels %zu", &n) != 1) fail("missing channel count");
  if (n > text.size() / 8) fail("channel count " + std::to_string(n) + " larger than the file");
  if (!std::getline(is, line)) fail("missing options");
  {
    float p, g, c;
    int limit, clip, nanz;
    if (std::sscanf(line.c_str(),
                    "options percentile %a gamma %a discrete_limit %d output_clamp %a clip_to_observed %d nan_to_zero %d",
                    &p, &g, &limit, &c, &clip, &nanz) != 6)
      fail("bad options line");
    s.options.percentile = p, s.options.gamma = g, s.options.discrete_limit = limit, s.options.output_clamp = c;
    s.options.clip_to_observed = clip != 0, s.options.nan_to_zero = nanz != 0;
  }
  s.channels.resize(n);
  for (size_t c = 0; c < n; ++c) {
    if (!std::getline(is, line)) fail("expected " + std::to_string(n) + " channels, found " + std::to_string(c));
    size_t index;
    int discrete;
    ChannelWhitening& w = s.channels[c];
    if (std::sscanf(line.c_str(), "%zu %a %a %a %a %a %d", &index, &w.lo, &w.hi, &w.scale, &w.bias, &w.nan_value,
                    &discrete) != 7 ||
        index != c)
      fail("bad line for channel " + std::to_string(c));
    w.discrete = discrete != 0;
  }
  if (std::getline(is, line) && !line.empty()) fail("unexpected data after the channels");
  return s;
}

void WhiteningStats::require_compatible(size_t expected_channels, std::string_view expected_tag,
                                        const std::string& path) const {
  if (channels.size() != expected_channels)
    throw std::runtime_error(path + ": whitening statistics are for " + std::to_string(channels.size()) +
                             " channels, the input has " + std::to_string(expected_channels));
  if (!expected_tag.empty() && tag != expected_tag)
    throw std::runtime_error(path + ": whitening statistics are for '" + tag + "', not '" + std::string(expected_tag) + "'");
}

}  // namespace st
