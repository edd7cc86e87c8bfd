// The checkpoint reader (nn/checkpoint.h): read_checkpoint_info, then load_checkpoint into a
// small model and its Adam state, the model the seed checkpoints are written from
// (seed_net.h), so mutations of them reach the shape and optimiser checks and the copies.
// Documented: std::runtime_error naming the file; the model is untouched unless the load
// succeeds.
//
// Input layout: byte 0 is a switch, the rest is the file. With bit 0 of the switch set the
// harness rewrites the header's payload size and the trailing checksum to match the bytes,
// so that mutations reach the payload parser; with it clear the file is written as it is.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "fuzz/fuzz_input.h"
#include "nn/adam.h"
#include "nn/checkpoint.h"
#include "fuzz/seed_net.h"

namespace {

constexpr size_t kHeader = 8 + 4 + 8, kTrailer = 8;

void repair(std::vector<uint8_t>& f) {
  if (f.size() < kHeader + kTrailer) return;
  const uint64_t payload = f.size() - kHeader - kTrailer;
  std::memcpy(f.data() + 12, &payload, 8);
  const uint64_t sum = st::fuzz::fnv1a(f.data() + kHeader, payload);
  std::memcpy(f.data() + kHeader + payload, &sum, 8);
}

struct Target {
  st::fuzz::SeedNet net;
  st::Adam adam{net.parameters()};
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static st::fuzz::ScratchFile file(".ckpt");
  static Target target;
  if (size == 0) return 0;
  std::vector<uint8_t> bytes(data + 1, data + size);
  if (data[0] & 1) repair(bytes);
  const std::string& path = file.write(bytes.data(), bytes.size());
  try {
    const st::CheckpointInfo info = st::read_checkpoint_info(path);
    (void)info;
    st::load_checkpoint(path, target.net, &target.adam);
  } catch (const std::runtime_error&) {
  } catch (...) {
    st::fuzz::unexpected_exception("checkpoint_fuzzer");
  }
  return 0;
}
