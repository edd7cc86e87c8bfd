// Lane kernels against eval_op, where a kernel takes a shortcut that must keep its bits.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "compiler/scalar_ops.h"
#include "runtime/exec_kernels.h"

namespace st {
namespace {

// Integer Div and Mod run through double division (exec_kernels.cpp, int_divmod): random
// operands of every size, the edge values (0, +-1, INT_MIN, INT_MAX, UINT_MAX) against
// each other, broadcast divisors and dividends, and chunk tails must give eval_op's bits.
TEST(ExecKernelsTest, IntegerDivisionAndModuloGiveTheBitsOfEvalOp) {
  std::mt19937 rng(7);
  const uint32_t edges[] = {0u, 1u, 2u, 3u, 7u, 0xffffffffu, 0xfffffffeu, 0x80000000u, 0x7fffffffu, 0x80000001u, 255u, 1000u};
  std::vector<uint32_t> xs, ys;
  for (uint32_t a : edges)
    for (uint32_t b : edges) xs.push_back(a), ys.push_back(b);
  for (int i = 0; i < 20000; ++i) {
    const int bits_x = int(rng() % 33), bits_y = int(rng() % 33);
    xs.push_back(bits_x == 32 ? rng() : rng() & ((1u << bits_x) - 1u));
    ys.push_back(bits_y == 32 ? rng() : rng() & ((1u << bits_y) - 1u));
  }
  std::vector<uint32_t> out(xs.size());
  std::vector<float> scratch(3 * 256);
  for (Type t : {Type::I32, Type::U32})
    for (Op op : {Op::Div, Op::Mod}) {
      const exec::Kernel kernel = exec::select_kernel(op, t, t);
      ASSERT_NE(kernel, nullptr);
      for (int shape = 0; shape < 3; ++shape)  // lanes / broadcast divisor / broadcast dividend
        for (size_t chunk : {size_t(256), size_t(13)}) {
          size_t bad = 0;
          for (size_t start = 0; start < xs.size(); start += chunk) {
            exec::KernelArgs k;
            k.n = std::min(chunk, xs.size() - start);
            k.arg[0] = xs.data() + start;
            k.arg[1] = ys.data() + start;
            k.scalar[0] = shape == 2;
            k.scalar[1] = shape == 1;
            k.dst = out.data() + start;
            k.scratch = scratch.data();
            kernel(k);
            for (size_t i = 0; i < k.n; ++i) {
              const uint32_t a = xs[start + (shape == 2 ? 0 : i)], b = ys[start + (shape == 1 ? 0 : i)];
              const uint32_t want = eval_op(op, t, t, Value{a}, Value{b}, Value{0u}).bits;
              if (out[start + i] != want && bad++ < 5)
                ADD_FAILURE() << op_name(op) << " " << type_name(t) << " " << a << ", " << b << ": got "
                              << out[start + i] << " want " << want;
            }
          }
          EXPECT_EQ(bad, 0u) << op_name(op) << " " << type_name(t) << " shape " << shape << " chunk " << chunk;
        }
    }
}

}  // namespace
}  // namespace st
