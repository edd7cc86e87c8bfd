// Each reduction pass alone on hand-built graphs: constants, duplicates, black boxes,
// affine neighbours.
#include <gtest/gtest.h>

#include "compiler/passes/drop_affine_neighbours.h"
#include "compiler/passes/drop_blackbox_internals.h"
#include "compiler/passes/drop_constants.h"
#include "compiler/passes/drop_duplicates.h"
#include "tests/compiler/passes_fixture.h"

namespace st {
namespace {

using testing::TestProgram;

TEST(PassesConstantsTest, DropsValuesThatDependOnlyOnUniformsAndLiterals) {
  TestProgram t;
  const NodeId x = t.frag_x();
  const NodeId time = t.time();
  const NodeId st = t.op(Op::Sin, {time});                 // uniform only: same at every pixel
  const NodeId tex_uniform = t.op(Op::Texture, {st, time, t.c(0)});
  const NodeId xt = t.mul(x, st);                          // varies with x
  const NodeId tex_varying = t.op(Op::Texture, {x, time, t.c(0)});
  t.output("fragColor", {t.add(xt, tex_uniform), tex_varying, t.c(1), t.c(1)});
  t.trace_reachable();
  ASSERT_TRUE(t.traced(time));

  const PassOutcome r = drop_constants(t.program);
  EXPECT_EQ(r.removed, 3u);  // iTime, sin(iTime), the texel at uniform coordinates
  EXPECT_FALSE(t.traced(time));
  EXPECT_FALSE(t.traced(st));
  EXPECT_FALSE(t.traced(tex_uniform));
  EXPECT_TRUE(t.traced(x));
  EXPECT_TRUE(t.traced(xt));
  EXPECT_TRUE(t.traced(tex_varying));
}

TEST(PassesDuplicatesTest, MergesSwappedOperandsSelfSelectsAndRepeats) {
  TestProgram t;
  t.program.builder_merged = 7;
  const NodeId x = t.frag_x(), y = t.frag_y();
  const NodeId xy = t.add(x, y);
  const NodeId yx = t.add(y, x);           // hash-consing keeps both: operand order differs
  const NodeId m1 = t.mul(xy, x);
  const NodeId m2 = t.mul(x, yx);          // equal to m1 once xy ~ yx
  const NodeId same = t.select(t.lt(x, y), x, x);
  t.output("fragColor", {m1, m2, same, xy});
  t.trace_reachable();
  t.program.trace.push_back(m1);           // listed twice
  const size_t before = t.program.trace.size();

  const PassOutcome r = drop_duplicates(t.program);
  EXPECT_EQ(r.removed, 4u);  // yx, m2, select(c,x,x), the repeated m1
  EXPECT_EQ(t.program.trace.size(), before - 4);
  EXPECT_TRUE(t.traced(xy));
  EXPECT_FALSE(t.traced(yx));
  EXPECT_TRUE(t.traced(m1));
  EXPECT_FALSE(t.traced(m2));
  EXPECT_FALSE(t.traced(same));
  EXPECT_NE(r.note.find("7 merged by hash-consing"), std::string::npos) << r.note;
}

TEST(PassesBlackBoxTest, OnlyReturnsReadByTheShaderStay) {
  TestProgram t;
  const NodeId x = t.frag_x(), y = t.frag_y();
  // call 0: a "length(x, y)" built-in: internals x*x, y*y, sum; returns sqrt
  t.program.blackbox_calls.push_back(BlackBoxCall{"length", {}, {}});
  t.b.blackbox = 0;
  const NodeId xx = t.mul(x, x), yy = t.mul(y, y), s = t.add(xx, yy), len = t.op(Op::Sqrt, {s});
  t.program.blackbox_calls[0].returns = {len};
  // call 1: a pragma'd "shade" that calls "inner" (call 2); inner's return is used only inside shade
  t.program.blackbox_calls.push_back(BlackBoxCall{"shade", {}, {}});
  t.program.blackbox_calls.push_back(BlackBoxCall{"inner", {}, {}});
  t.b.blackbox = 2;
  const NodeId inner = t.op(Op::Sin, {x});
  t.program.blackbox_calls[2].returns = {inner};
  t.b.blackbox = 1;
  const NodeId shade_tmp = t.mul(inner, y);
  const NodeId shade = t.op(Op::Cos, {shade_tmp});
  t.program.blackbox_calls[1].returns = {shade};
  t.b.blackbox = -1;
  const NodeId out = t.add(len, shade);
  t.output("fragColor", {out, out, out, t.c(1)});
  t.trace_reachable();

  const PassOutcome r = drop_blackbox_internals(t.program);
  EXPECT_EQ(t.program.trace, (std::vector<NodeId>{x, y, len, shade, out}));
  EXPECT_EQ(r.removed, 5u);  // xx, yy, s, inner (hidden inside shade), shade_tmp
}

TEST(PassesAffineTest, DropsConstantOffsetsAndScalesOfTracedNeighbours) {
  TestProgram t;
  const NodeId x = t.frag_x(), y = t.frag_y();
  const NodeId two_x = t.mul(t.c(2), x);
  const NodeId chain = t.add(two_x, t.c(3));     // 2x + 3: affine of an affine of x
  const NodeId neg = t.op(Op::Neg, {chain});
  const NodeId half = t.op(Op::Div, {x, t.c(2)});
  const NodeId by_zero = t.op(Op::Div, {x, t.c(0)});  // not affine
  const NodeId xy = t.mul(x, y);                 // not affine: y is no constant
  const NodeId c_minus = t.sub(t.c(1), xy);      // 1 - xy: affine
  // An affine step of a value hidden in a black box is the only witness: kept.
  t.program.blackbox_calls.push_back(BlackBoxCall{"f", {}, {}});
  t.b.blackbox = 0;
  const NodeId hidden = t.op(Op::Sin, {y});
  t.b.blackbox = -1;
  const NodeId hidden_plus = t.add(hidden, t.c(1));
  const NodeId sum1 = t.add(neg, half), sum2 = t.add(by_zero, c_minus);
  t.output("fragColor", {sum1, sum2, hidden_plus, t.c(1)});
  t.trace_reachable();
  std::erase(t.program.trace, hidden);  // as the blackbox pass leaves it

  const PassOutcome r = drop_affine_neighbours(t.program);
  EXPECT_EQ(r.removed, 5u);
  for (NodeId gone : {two_x, chain, neg, half, c_minus}) EXPECT_FALSE(t.traced(gone)) << gone;
  for (NodeId kept : {x, y, by_zero, xy, hidden_plus, sum1, sum2}) EXPECT_TRUE(t.traced(kept)) << kept;
}

}  // namespace
}  // namespace st
