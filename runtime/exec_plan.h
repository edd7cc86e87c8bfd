// The executor's linearised form of a Program: which values are scalars (constants and
// uniform-only expressions, evaluated once per run), which are instructions over lanes,
// the buffer slot of each instruction's result (reused once its last user has run), the
// guard-based skipping information, and where every output and trace plane comes from.
#pragma once

#include <cstdint>
#include <vector>

#include "compiler/ir.h"
#include "runtime/exec_kernels.h"

namespace st::exec {

// Where a value lives while a chunk runs.
struct Location {
  enum Kind : uint8_t { Slot, Scalar, Input } kind = Slot;
  uint32_t index = 0;  // slot index, index into the per-run scalar table, or input slot
};

// One plane fed by a node: output_planes[plane] or trace_planes[plane].
struct PlaneWrite {
  uint32_t plane = 0;
  bool output = false;
  Type type = Type::F32;
};

struct Instruction {
  Kernel kernel = nullptr;
  uint32_t imm = 0;
  uint8_t num_args = 0;
  Location args[3];
  uint32_t dst = 0;            // slot
  NodeId node = kNoNode;
  int32_t skip_flag = -1;      // skip when this guard flag is false (no lane needs it)
  uint32_t skip_to = 0;        // next instruction to run when skipped: past the whole
                               // stretch whose guards imply this one's
  int32_t sets_flag = -1;      // the value is a guard: record whether any lane is true
  int32_t zero_flag = -1;      // a bool And with a flagged operand: where that flag is
                               // false the result is all zero, stored without the kernel
  bool zero_unread = false;    // ... and then not even stored: every reader of the value
                               // is skipped or zeroed by zero_flag or by its own flag
  uint32_t first_write = 0, num_writes = 0;  // into Plan::writes
};

// A scalar computed once per run, in order: Const, uniform Input, or an op over earlier
// scalars (evaluated with eval_op, i.e. the C library). Step i fills scalar table entry i.
struct ScalarStep {
  enum Kind : uint8_t { Constant, Uniform, Compute } kind = Constant;
  Op op = Op::Const;
  Type type = Type::F32, arg_type = Type::F32;
  uint8_t num_args = 0;
  uint32_t args[3] = {0, 0, 0};  // scalar table indices
  uint32_t value = 0;            // Constant: the bits; Uniform: the input slot
};

// A plane whose node is not an instruction (scalar or input): written per chunk.
struct DirectWrite {
  Location from;
  PlaneWrite to;
};

// Instruction i's skipping, kept apart from the instructions so that walking over a
// long skipped stretch touches 8 bytes per instruction, not a whole Instruction.
struct Skip {
  int32_t flag = -1;   // as Instruction::skip_flag
  uint32_t to = 0;     // as Instruction::skip_to
};

struct Plan {
  std::vector<Instruction> instructions;
  std::vector<Skip> skips;  // one per instruction
  std::vector<PlaneWrite> writes;
  std::vector<DirectWrite> direct_writes;
  std::vector<ScalarStep> scalar_steps;
  std::vector<uint32_t> inputs_read;  // input slots read per lane (must be non-null)
  std::vector<uint32_t> uniforms_read;  // uniform input slots read (must be non-null)
  size_t num_scalars = 0;
  size_t num_slots = 0;
  size_t num_flags = 0;
  size_t output_planes = 0, trace_planes = 0;
  size_t skippable = 0;  // instructions that may be skipped by guard
};

// with_trace: the trace channels are computed and written (runs given trace planes);
// without, only what the outputs need is computed, and trace nodes may be skipped too.
Plan build_plan(const Program& program, bool with_trace);

}  // namespace st::exec
