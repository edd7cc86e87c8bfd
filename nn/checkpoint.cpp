// SPDX-License-Identifier: MIT
#include "nn/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace st {

namespace {

constexpr char kMagic[8] = {'S', 'T', 'N', 'N', 'C', 'K', 'P', 'T'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderBytes = 8 + 4 + 8;
constexpr size_t kTrailerBytes = 8;

uint64_t fnv1a(const uint8_t* data, size_t size) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i < size; ++i) {
    h ^= data[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

class Writer {
 public:
  template <typename T>
  void pod(T v) {
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void str(const std::string& s) {
    pod<uint32_t>(uint32_t(s.size()));
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  void floats(const float* f, size_t n) {
    const auto* p = reinterpret_cast<const uint8_t*>(f);
    bytes.insert(bytes.end(), p, p + n * sizeof(float));
  }
  void tensor(const std::string& name, const Tensor& t) {
    str(name);
    pod<int32_t>(t.n());
    pod<int32_t>(t.c());
    pod<int32_t>(t.h());
    pod<int32_t>(t.w());
    floats(t.data(), t.size());
  }
  std::vector<uint8_t> bytes;
};

// Bounds-checked reader over the (already checksummed) payload; overruns are corruption.
class Reader {
 public:
  Reader(const uint8_t* data, size_t size, const std::string& path) : p_(data), end_(data + size), path_(path) {}
  template <typename T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  std::string str() {
    const uint32_t n = pod<uint32_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  struct RawTensor {
    std::string name;
    int32_t n, c, h, w;
    const uint8_t* data;
    size_t size() const { return size_t(n) * c * h * w; }
  };
  RawTensor tensor() {
    RawTensor t;
    t.name = str();
    t.n = pod<int32_t>();
    t.c = pod<int32_t>();
    t.h = pod<int32_t>();
    t.w = pod<int32_t>();
    if (t.n < 0 || t.c < 0 || t.h < 0 || t.w < 0) fail("negative tensor dimension for '" + t.name + "'");
    const double bytes = double(t.n) * t.c * t.h * t.w * sizeof(float);
    if (bytes > double(end_ - p_)) fail("tensor '" + t.name + "' runs past the end of the file");
    t.data = p_;
    p_ += t.size() * sizeof(float);
    return t;
  }
  void raw_floats(size_t n, const uint8_t*& out) {
    need(n * sizeof(float));
    out = p_;
    p_ += n * sizeof(float);
  }
  bool at_end() const { return p_ == end_; }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error("checkpoint '" + path_ + "': corrupted: " + why);
  }

 private:
  void need(size_t n) const {
    if (size_t(end_ - p_) < n) fail("record runs past the end of the payload");
  }
  const uint8_t* p_;
  const uint8_t* end_;
  std::string path_;
};

struct ParsedCheckpoint {
  std::vector<uint8_t> file;  // keeps the RawTensor data alive
  CheckpointInfo info;
  std::vector<Reader::RawTensor> tensors;
  struct Moments {
    std::string name;
    size_t size;
    const uint8_t *m, *v;
  };
  std::vector<Moments> moments;
};

ParsedCheckpoint parse(const std::string& path) {
  ParsedCheckpoint pc;
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error("checkpoint '" + path + "': cannot open file");
  const std::streamoff size = in.tellg();
  in.seekg(0);
  pc.file.resize(size_t(std::max<std::streamoff>(size, 0)));
  if (!in.read(reinterpret_cast<char*>(pc.file.data()), std::streamsize(pc.file.size())))
    throw std::runtime_error("checkpoint '" + path + "': cannot read file");
  const auto& f = pc.file;
  const std::string where = "checkpoint '" + path + "': ";
  if (f.size() < sizeof(kMagic) || std::memcmp(f.data(), kMagic, sizeof(kMagic)) != 0)
    throw std::runtime_error(where + "not a shadetrace nn checkpoint (bad magic)");
  if (f.size() < kHeaderBytes + kTrailerBytes)
    throw std::runtime_error(where + "truncated (" + std::to_string(f.size()) + " bytes)");
  uint32_t version;
  uint64_t payload;
  std::memcpy(&version, f.data() + 8, 4);
  std::memcpy(&payload, f.data() + 12, 8);
  if (version != kVersion)
    throw std::runtime_error(where + "unsupported version " + std::to_string(version) + " (this build reads " +
                             std::to_string(kVersion) + ")");
  const size_t expected = kHeaderBytes + kTrailerBytes;
  if (payload > f.size() || f.size() - expected < payload)
    throw std::runtime_error(where + "truncated (" + std::to_string(f.size()) + " bytes, header announces " +
                             std::to_string(payload + expected) + ")");
  if (f.size() - expected != payload)
    throw std::runtime_error(where + "corrupted: " + std::to_string(f.size() - expected - payload) +
                             " unexpected bytes after the payload");
  uint64_t stored;
  std::memcpy(&stored, f.data() + kHeaderBytes + payload, 8);
  if (fnv1a(f.data() + kHeaderBytes, payload) != stored)
    throw std::runtime_error(where + "corrupted (checksum mismatch)");

  Reader r(f.data() + kHeaderBytes, payload, path);
  pc.info.version = version;
  pc.info.architecture = r.str();
  const uint32_t meta = r.pod<uint32_t>();
  for (uint32_t i = 0; i < meta; ++i) {
    std::string k = r.str();
    pc.info.metadata[k] = r.str();
  }
  const uint32_t count = r.pod<uint32_t>();
  for (uint32_t i = 0; i < count; ++i) {
    pc.tensors.push_back(r.tensor());
    pc.info.tensor_names.push_back(pc.tensors.back().name);
  }
  const uint8_t has_opt = r.pod<uint8_t>();
  if (has_opt > 1) r.fail("bad optimiser flag");
  pc.info.has_optimizer = has_opt == 1;
  if (pc.info.has_optimizer) {
    pc.info.optimizer_step = r.pod<int64_t>();
    const uint32_t n = r.pod<uint32_t>();
    for (uint32_t i = 0; i < n; ++i) {
      ParsedCheckpoint::Moments mo;
      mo.name = r.str();
      mo.size = r.pod<uint64_t>();
      r.raw_floats(mo.size, mo.m);
      r.raw_floats(mo.size, mo.v);
      pc.moments.push_back(mo);
    }
  }
  if (!r.at_end()) r.fail("unexpected data after the last record");
  return pc;
}

bool write_all(int fd, const uint8_t* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n, size -= size_t(n);
  }
  return true;
}

// Writes `bytes` to `path` whole or not at all. The bytes go into a file with no name (O_TMPFILE
// in the target's folder) that is named only once complete and then renamed over the target,
// so a process killed while writing a checkpoint of a hundred megabytes leaves nothing behind.
// File systems without O_TMPFILE get a named temporary instead.
void write_whole_file(const std::string& path, const std::vector<uint8_t>& bytes) {
  const std::string where = "checkpoint '" + path + "': ";
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (folder.empty()) folder = ".";
  int fd = ::open(folder.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
  const bool unnamed = fd >= 0;
  if (!unnamed) fd = ::open(tmp.c_str(), O_CREAT | O_TRUNC | O_WRONLY | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(where + "cannot create a file in '" + folder.string() + "': " + std::strerror(errno));
  const auto fail = [&](const std::string& what) {
    const int error = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw std::runtime_error(where + what + ": " + std::strerror(error));
  };
  if (!write_all(fd, bytes.data(), bytes.size())) fail("write failed (disk full?)");
  if (unnamed) {
    ::unlink(tmp.c_str());  // a leftover of a process with our PID
    const std::string self = "/proc/self/fd/" + std::to_string(fd);
    if (::linkat(AT_FDCWD, self.c_str(), AT_FDCWD, tmp.c_str(), AT_SYMLINK_FOLLOW) != 0) fail("cannot name the file");
  }
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(where + "write failed: " + std::strerror(error));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(where + "cannot rename temporary file: " + std::strerror(error));
  }
}

}  // namespace

void save_checkpoint(const std::string& path, Module& model, const Adam* optimizer, const CheckpointMetadata& metadata) {
  Writer w;
  w.str(model.describe());
  w.pod<uint32_t>(uint32_t(metadata.size()));
  for (const auto& [k, v] : metadata) {
    w.str(k);
    w.str(v);
  }
  auto params = model.parameters();
  auto buffers = model.buffers();
  w.pod<uint32_t>(uint32_t(params.size() + buffers.size()));
  for (Parameter* p : params) w.tensor(p->name, p->value);
  for (auto& [name, t] : buffers) w.tensor(name, *t);
  w.pod<uint8_t>(optimizer ? 1 : 0);
  if (optimizer) {
    const Adam& opt = *optimizer;
    w.pod<int64_t>(opt.step_count());
    w.pod<uint32_t>(uint32_t(opt.parameters().size()));
    for (size_t i = 0; i < opt.parameters().size(); ++i) {
      w.str(opt.parameters()[i]->name);
      w.pod<uint64_t>(opt.first_moments()[i].size());
      w.floats(opt.first_moments()[i].data(), opt.first_moments()[i].size());
      w.floats(opt.second_moments()[i].data(), opt.second_moments()[i].size());
    }
  }
  Writer file;
  for (char ch : kMagic) file.pod<char>(ch);
  file.pod<uint32_t>(kVersion);
  file.pod<uint64_t>(w.bytes.size());
  file.bytes.insert(file.bytes.end(), w.bytes.begin(), w.bytes.end());
  file.pod<uint64_t>(fnv1a(w.bytes.data(), w.bytes.size()));

  write_whole_file(path, file.bytes);
}

CheckpointMetadata load_checkpoint(const std::string& path, Module& model, Adam* optimizer) {
  ParsedCheckpoint pc = parse(path);
  const std::string where = "checkpoint '" + path + "': ";
  if (pc.info.architecture != model.describe())
    throw std::runtime_error(where + "architecture mismatch: file has " + pc.info.architecture + ", model is " +
                             model.describe());
  // Every target tensor, by name: parameters then buffers.
  std::vector<std::pair<std::string, Tensor*>> targets;
  auto params = model.parameters();
  for (Parameter* p : params) targets.emplace_back(p->name, &p->value);
  for (auto& b : model.buffers()) targets.push_back(b);
  if (targets.size() != pc.tensors.size())
    throw std::runtime_error(where + "has " + std::to_string(pc.tensors.size()) + " tensors, model expects " +
                             std::to_string(targets.size()));
  for (size_t i = 0; i < targets.size(); ++i) {
    const auto& raw = pc.tensors[i];
    const Tensor& t = *targets[i].second;
    if (raw.name != targets[i].first)
      throw std::runtime_error(where + "tensor " + std::to_string(i) + " is '" + raw.name + "', model expects '" +
                               targets[i].first + "'");
    if (raw.n != t.n() || raw.c != t.c() || raw.h != t.h() || raw.w != t.w())
      throw std::runtime_error(where + "tensor '" + raw.name + "' has shape (" + std::to_string(raw.n) + ", " +
                               std::to_string(raw.c) + ", " + std::to_string(raw.h) + ", " + std::to_string(raw.w) +
                               "), model expects " + t.shape_string());
  }
  const bool load_opt = optimizer && pc.info.has_optimizer;
  if (load_opt) {
    const auto& ops = optimizer->parameters();
    if (ops.size() != pc.moments.size())
      throw std::runtime_error(where + "optimiser state covers " + std::to_string(pc.moments.size()) +
                               " parameters, optimiser has " + std::to_string(ops.size()));
    for (size_t i = 0; i < ops.size(); ++i)
      if (pc.moments[i].name != ops[i]->name || pc.moments[i].size != ops[i]->value.size())
        throw std::runtime_error(where + "optimiser state for '" + pc.moments[i].name +
                                 "' does not match optimiser parameter '" + ops[i]->name + "'");
  }
  // Validated: now copy.
  for (size_t i = 0; i < targets.size(); ++i)
    std::memcpy(targets[i].second->data(), pc.tensors[i].data, targets[i].second->size() * sizeof(float));
  if (load_opt) {
    for (size_t i = 0; i < pc.moments.size(); ++i) {
      std::memcpy(optimizer->first_moments()[i].data(), pc.moments[i].m, pc.moments[i].size * sizeof(float));
      std::memcpy(optimizer->second_moments()[i].data(), pc.moments[i].v, pc.moments[i].size * sizeof(float));
    }
    optimizer->set_step_count(pc.info.optimizer_step);
  }
  return pc.info.metadata;
}

CheckpointInfo read_checkpoint_info(const std::string& path) { return parse(path).info; }

}  // namespace st
