// Lowering: walks the syntax tree, checks types with GLSL ES 3.00 strictness, and builds
// the scalar SSA graph at the same time (one pass: a value's type and its scalar nodes are
// produced together). Functions are inlined at each call; loops are unrolled; branches
// are if-converted under execution masks: every assignment made while the mask is not
// known to be true becomes select(mask, new, old).
//
// The class is split over lower_core.cpp (nodes, masks, variables, functions, the entry
// point), lower_stmt.cpp (statements and loops), lower_expr.cpp (expressions) and
// lower_builtins.cpp (GLSL built-in functions).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "compiler/ast.h"
#include "compiler/compile.h"
#include "compiler/diagnostics.h"
#include "compiler/ir.h"
#include "compiler/types.h"

namespace st {

// A typed value: its scalar nodes in slot order. Error-typed values carry no nodes and
// silence follow-up errors.
struct RValue {
  TypeDesc type;
  std::vector<NodeId> s;
  bool ok() const { return type.ok(); }
};

enum class VarKind { Local, Global, Const, Input, Output };

struct Variable {
  std::string name;
  TypeDesc type;
  std::vector<NodeId> slots;  // current value; for inputs kNoNode until first read
  VarKind kind = VarKind::Local;
  bool read_only = false;
  InputKind input_kind = InputKind::Uniform;
  std::string input_name;     // for inputs: the InputSlot name ("fragCoord" for any param name)
  SourceLoc loc;
  size_t scope = 0;           // index of the scope that declared it
  bool escapes = false;       // out/inout parameter: read by the caller after a `return`
  bool precise = false;       // declared `precise`: every value stored is a Program::precise_values root
};

// A place that can be assigned: for each alternative (one unless a dynamic index is
// involved) the condition under which it is the target and the slots it covers.
struct LValue {
  int var = -1;
  TypeDesc type;
  struct Alt {
    NodeId cond = kNoNode;  // kNoNode: always
    std::vector<int> slots;
  };
  std::vector<Alt> alts;
  bool ok() const { return var >= 0 && type.ok(); }
};

class Lowerer {
 public:
  Lowerer(const TranslationUnit& tu, DiagnosticSink& diags, const CompileOptions& options, Program& program);
  // Lowers the whole shader into the program (entry point mainImage). Functions never
  // called are type-checked separately so their errors are reported too.
  void lower_shader();
  // Type-checks one function body on its own (parameters bound to placeholder inputs).
  void check_function(const FunctionDecl& fn);
  const std::vector<bool>& functions_used() const { return used_; }

 private:
  // ---- nodes (lower_core.cpp) ----
  NodeId mk(Op op, Type type, std::initializer_list<NodeId> args, uint32_t imm = 0);
  NodeId cf(float v);
  NodeId ci(int32_t v);
  NodeId cu(uint32_t v);
  NodeId cb(bool v);
  NodeId zero_of(Base b);
  NodeId one_of(Base b);
  bool is_const(NodeId n) const { return g()[n].op == Op::Const; }
  bool is_true(NodeId n) const { return is_const(n) && g()[n].imm != 0; }
  bool is_false(NodeId n) const { return is_const(n) && g()[n].imm == 0; }
  NodeId and_(NodeId a, NodeId b);
  NodeId or_(NodeId a, NodeId b);
  NodeId not_(NodeId a);
  NodeId unguarded(Op op, NodeId a, NodeId b);
  NodeId select_(NodeId c, NodeId a, NodeId b);
  NodeId merge_(NodeId c, NodeId a, NodeId b);  // select that is needed everywhere (no guard)
  Graph& g() const { return program_.graph; }
  void widen_guards(NodeId id);
  void set_mask(NodeId m);
  void at(SourceLoc loc) { builder_.loc = loc; }

  // ---- types and values ----
  TypeDesc resolve_type(const TypeSpec& ts, bool allow_unsized = false);
  int const_int(const Expr& e, const char* what);  // evaluates a constant int expression
  RValue error_value() const { return RValue{}; }
  RValue zero_value(const TypeDesc& t);
  RValue slice(const RValue& v, int first, const TypeDesc& t) const;
  std::string tname(const TypeDesc& t) const { return types_.name(t); }
  void name_new_nodes(const std::vector<NodeId>& nodes, size_t first_new, const std::string& var,
                      const TypeDesc& t, const std::vector<int>* slots = nullptr);

  // ---- variables and scopes ----
  int declare(Variable v, SourceLoc loc);
  int lookup(const std::string& name) const;
  void push_scope();
  void pop_scope();
  std::vector<std::string> visible_names() const;
  RValue read_var(int var);
  NodeId input_node(Variable& v, int slot);
  // The Input node of one component of a named input, its Program::inputs slot made on first use.
  NodeId input_leaf(const std::string& name, int component, InputKind kind, Type type, const std::string& node_name);
  void store(const LValue& lv, const RValue& value, SourceLoc loc);
  RValue load(const LValue& lv);
  std::string var_display_name(const LValue& lv, int slot_index) const;

  // ---- globals, functions, entry ----
  void declare_builtin_uniforms();
  void declare_poisoned(const std::string& name, SourceLoc loc);
  void lower_globals();
  void lower_global_variable(const Stmt& decl);
  void register_function(size_t index);
  struct FunctionSig {
    const FunctionDecl* decl = nullptr;
    size_t index = 0;
    TypeDesc ret;
    std::vector<TypeDesc> params;
    bool ok = true;
  };
  RValue call_user(const Expr& call, std::vector<FunctionSig*>& candidates);
  RValue call_pure_or_inline(FunctionSig& sig, std::vector<RValue>& in_args, std::vector<LValue>& out_args,
                             SourceLoc loc);
  std::vector<NodeId> global_slots() const;
  RValue inline_call(FunctionSig& sig, std::vector<RValue>& in_args, std::vector<LValue>& out_args, SourceLoc loc);
  std::string signature_text(const std::string& name, const std::vector<TypeDesc>& args) const;

  // ---- statements (lower_stmt.cpp) ----
  void lower_block(const std::vector<StmtPtr>& stmts, bool new_scope);
  void lower_stmt(const Stmt& s);
  void lower_decl(const Stmt& s);
  void lower_if(const Stmt& s);
  void lower_loop(const Stmt& s);
  void lower_switch(const Stmt& s);
  void lower_jump(const Stmt& s);
  NodeId kill_mask();          // lanes that left the current block by a jump
  NodeId cond_value(const Expr& e, const char* what);
  // A loop condition, lowered as any && chain, with the operands of its top-level && chain
  // and their values, in order.
  NodeId loop_condition(const Expr& e, std::vector<const Expr*>& operands, std::vector<NodeId>& values);
  // The value of bool/int node n on the lanes where every node of `truths` is true, when
  // that is a constant (e.g. a loop counter advanced under the loop's own mask).
  std::optional<uint32_t> value_assuming(NodeId n, const std::unordered_set<NodeId>& truths);

  // ---- expressions (lower_expr.cpp) ----
  RValue lower(const Expr& e);
  RValue lower_expr(const Expr& e);
  LValue lower_lvalue(const Expr& e, bool for_write);
  bool is_lvalue_expr(const Expr& e) const;
  RValue lower_binary(const Expr& e);
  RValue arith(Operator op, const RValue& a, const RValue& b, SourceLoc loc);
  RValue compare_equal(bool equal, const RValue& a, const RValue& b, SourceLoc loc);
  RValue lower_unary(const Expr& e);
  RValue lower_incdec(const Expr& e, bool prefix);
  RValue lower_assign(const Expr& e);
  RValue lower_ternary(const Expr& e);
  RValue lower_logical(const Expr& e);
  RValue lower_construct(const Expr& e);
  RValue construct(const TypeDesc& t, std::vector<RValue>& args, SourceLoc loc);
  RValue convert_to(const RValue& v, Base to);
  NodeId convert_scalar(NodeId n, Base from, Base to);
  RValue member(const RValue& base, const std::string& field, SourceLoc loc);
  bool swizzle_indices(const TypeDesc& t, const std::string& field, SourceLoc loc, std::vector<int>& idx);
  RValue index_value(const RValue& base, const RValue& index, const Expr& index_expr, SourceLoc loc);
  RValue lower_call(const Expr& e);
  RValue lower_modf(const Expr& e);
  int element_slots(const TypeDesc& t, TypeDesc& elem, int& count, SourceLoc loc);

  // ---- built-ins (lower_builtins.cpp) ----
  std::optional<RValue> builtin_call(const std::string& name, std::vector<RValue>& args, SourceLoc loc);
  // One call of a built-in while it is lowered: its name, arguments and place, and the
  // black-box record it opened (-1: none).
  struct BuiltinCall {
    const std::string& name;
    std::vector<RValue>& args;
    SourceLoc loc;
    int blackbox = -1;
  };
  using BuiltinLowering = RValue (Lowerer::*)(BuiltinCall&);
  static const std::unordered_map<std::string, BuiltinLowering>& builtin_table();
  bool float_arg(const BuiltinCall& c, size_t i) const;    // a float scalar or vector
  bool numeric_arg(const BuiltinCall& c, size_t i) const;  // a numeric scalar or vector
  NodeId component(const BuiltinCall& c, size_t i, size_t k) const;  // a scalar argument broadcast
  RValue no_overload(const BuiltinCall& c);
  // op applied to the arguments 0 and 1 component by component (they have one shape).
  RValue pairwise(const BuiltinCall& c, Op op, Type type, TypeDesc result);
  void open_blackbox(BuiltinCall& c);
  RValue close_blackbox(BuiltinCall& c, RValue r);
  RValue lower_unary_float(BuiltinCall& c);
  RValue lower_angle_units(BuiltinCall& c);
  RValue lower_abs_sign(BuiltinCall& c);
  RValue lower_atan(BuiltinCall& c);
  RValue lower_pow(BuiltinCall& c);
  RValue lower_mod_min_max(BuiltinCall& c);
  RValue lower_clamp(BuiltinCall& c);
  RValue lower_mix(BuiltinCall& c);
  RValue lower_step(BuiltinCall& c);
  RValue lower_smoothstep(BuiltinCall& c);
  RValue lower_isnan_isinf(BuiltinCall& c);
  RValue lower_bit_casts(BuiltinCall& c);
  RValue lower_geometric(BuiltinCall& c);
  RValue lower_cross(BuiltinCall& c);
  RValue lower_faceforward(BuiltinCall& c);
  RValue lower_reflect(BuiltinCall& c);
  RValue lower_refract(BuiltinCall& c);
  RValue lower_matrix_comp_mult(BuiltinCall& c);
  RValue lower_outer_product(BuiltinCall& c);
  RValue lower_square_matrix_functions(BuiltinCall& c);
  RValue lower_vector_comparisons(BuiltinCall& c);
  RValue lower_bool_vector_functions(BuiltinCall& c);
  RValue lower_texture_size_call(BuiltinCall& c);
  RValue lower_texture_lookup(BuiltinCall& c);
  bool is_builtin_function(const std::string& name) const;
  RValue builtin_error(const std::string& name, const std::vector<RValue>& args, SourceLoc loc);
  NodeId dot_nodes(const std::vector<NodeId>& a, const std::vector<NodeId>& b);
  RValue mat_mul(const RValue& a, const RValue& b);
  NodeId determinant_nodes(const std::vector<NodeId>& m, int n);
  RValue texture_call(const std::string& name, std::vector<RValue>& args, SourceLoc loc);
  RValue texel_fetch(std::vector<RValue>& args, SourceLoc loc);
  RValue texture_size(std::vector<RValue>& args, SourceLoc loc);
  int sampler_channel(const RValue& sampler, SourceLoc loc);
  NodeId channel_resolution(int channel, int component, SourceLoc loc);

  // ---- derivatives (lower_derivatives.cpp) ----
  struct Neighbour {
    NodeId there = kNoNode;   // the node as the quad neighbour computes it
    int renderer_input = -1;  // a renderer input (Program::inputs index) it depends on, or -1
  };
  RValue derivative(const std::string& name, const RValue& arg, SourceLoc loc);
  NodeId quad_parity(int axis);
  Neighbour at_neighbour(NodeId root, int axis, NodeId step);
  std::unordered_map<NodeId, Neighbour> neighbour_memo_[2];  // by axis

  const TranslationUnit& tu_;
  DiagnosticSink& diags_;
  const CompileOptions& options_;
  Program& program_;
  GraphBuilder builder_;
  TypeTable types_;

  std::vector<Variable> vars_;
  std::vector<std::unordered_map<std::string, int>> scopes_;
  std::vector<size_t> scope_var_base_;  // vars_.size() when each scope opened
  // The mask under which statements directly in each scope run. A lane outside it has
  // left the scope (or never entered it), so that scope's variables are dead for it:
  // an assignment made under exactly this mask needs no select.
  std::vector<NodeId> scope_mask_;
  std::vector<int> output_vars_;        // global `out` variables in declaration order
  std::unordered_map<std::string, std::vector<FunctionSig>> functions_;
  std::vector<bool> used_;
  std::unordered_set<std::string> blackbox_names_;
  std::unordered_map<std::string, int> input_slots_;  // "name#component" -> Program::inputs index
  std::unordered_set<std::string> suffix_warned_;

  NodeId mask_ = kNoNode;
  struct Frame {
    const FunctionDecl* fn = nullptr;
    size_t scope_base = 0;
    size_t breakable_base = 0;
    TypeDesc ret;
    std::vector<NodeId> ret_slots;
    NodeId returned = kNoNode;
  };
  std::vector<Frame> frames_;
  // Calls already lowered, by (function, mask, arguments, non-input globals). A function
  // with only `in` parameters that writes no global and holds no black box lowers to the
  // same hash-consed nodes every time it meets the same key, so the first result is
  // reused: a chain f_i(x) = f_{i-1}(x) + f_{i-1}(x) then costs linear, not exponential, time.
  struct CallMemo {
    RValue result;
    bool jumped = false;  // its body lowered a jump statement (callers refresh their masks)
  };
  std::map<std::vector<NodeId>, CallMemo> call_memo_;
  std::unordered_set<size_t> impure_functions_;  // FunctionSig::index of those that failed the test
  long inlined_calls_ = 0;
  struct Breakable {
    bool is_loop = true;
    NodeId broken = kNoNode;
    NodeId continued = kNoNode;
  };
  std::vector<Breakable> breakables_;
  long jumps_ = 0;  // jump statements lowered so far (to know when masks must be refreshed)
  int current_loop_ = -1;
  int current_iteration_ = 0;
  long total_iterations_ = 0;
  bool check_only_ = false;
  // First node created by the statement being lowered: its unnamed temporaries are named
  // after the variable the statement assigns ("what is this channel?" -> "col").
  size_t stmt_first_node_ = 0;
  void name_statement_temporaries(const std::string& var);
};

}  // namespace st
