// The syntax tree of one shader, as the parser builds it. Types are still names here;
// the lowering resolves and checks them while it builds the SSA graph.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "compiler/ir.h"

namespace st {

struct Expr;
struct Stmt;
using ExprPtr = std::unique_ptr<Expr>;
using StmtPtr = std::unique_ptr<Stmt>;

// A type as written: `vec3`, `Material`, `float[4]` (array size expression or unsized).
struct TypeSpec {
  std::string name;
  SourceLoc loc;
  bool is_array = false;
  std::shared_ptr<Expr> array_size;  // null with is_array: unsized (`float[](...)`)
};

// The operators of expressions. Unary minus and plus are Sub and Add; an assignment is
// Assign or the compound form of a binary operator (compound_operation gives it).
enum class Operator : uint8_t {
  None,
  Add, Sub, Mul, Div, Mod, BitAnd, BitOr, BitXor, Shl, Shr,  // arithmetic and bitwise
  Lt, Le, Gt, Ge, Eq, Ne,                                     // comparisons
  LogicalAnd, LogicalOr, LogicalXor, Not, BitNot, Inc, Dec,
  Assign, AddAssign, SubAssign, MulAssign, DivAssign, ModAssign, AndAssign, OrAssign, XorAssign, ShlAssign,
  ShrAssign,
};

inline constexpr std::array<std::pair<Operator, std::string_view>, 34> kOperatorSpellings = {{
    {Operator::Add, "+"},         {Operator::Sub, "-"},         {Operator::Mul, "*"},
    {Operator::Div, "/"},         {Operator::Mod, "%"},         {Operator::BitAnd, "&"},
    {Operator::BitOr, "|"},       {Operator::BitXor, "^"},      {Operator::Shl, "<<"},
    {Operator::Shr, ">>"},        {Operator::Lt, "<"},          {Operator::Le, "<="},
    {Operator::Gt, ">"},          {Operator::Ge, ">="},         {Operator::Eq, "=="},
    {Operator::Ne, "!="},         {Operator::LogicalAnd, "&&"}, {Operator::LogicalOr, "||"},
    {Operator::LogicalXor, "^^"}, {Operator::Not, "!"},         {Operator::BitNot, "~"},
    {Operator::Inc, "++"},        {Operator::Dec, "--"},        {Operator::Assign, "="},
    {Operator::AddAssign, "+="},  {Operator::SubAssign, "-="},  {Operator::MulAssign, "*="},
    {Operator::DivAssign, "/="},  {Operator::ModAssign, "%="},  {Operator::AndAssign, "&="},
    {Operator::OrAssign, "|="},   {Operator::XorAssign, "^="},  {Operator::ShlAssign, "<<="},
    {Operator::ShrAssign, ">>="},
}};

// The operator a token spells (None for any other text) and back (for messages).
constexpr Operator operator_from_spelling(std::string_view text) {
  for (const auto& [op, spelling] : kOperatorSpellings)
    if (spelling == text) return op;
  return Operator::None;
}
constexpr std::string_view operator_spelling(Operator op) {
  for (const auto& [o, spelling] : kOperatorSpellings)
    if (o == op) return spelling;
  return "";
}
// a op= b computes a op b: the binary operator of a compound assignment (None for `=`).
constexpr Operator compound_operation(Operator assign) {
  switch (assign) {
    case Operator::AddAssign: return Operator::Add;
    case Operator::SubAssign: return Operator::Sub;
    case Operator::MulAssign: return Operator::Mul;
    case Operator::DivAssign: return Operator::Div;
    case Operator::ModAssign: return Operator::Mod;
    case Operator::AndAssign: return Operator::BitAnd;
    case Operator::OrAssign: return Operator::BitOr;
    case Operator::XorAssign: return Operator::BitXor;
    case Operator::ShlAssign: return Operator::Shl;
    case Operator::ShrAssign: return Operator::Shr;
    default: return Operator::None;
  }
}

enum class ExprKind {
  IntLit, UintLit, FloatLit, BoolLit, Ident,
  Unary,      // op: Sub, Add, Not, BitNot, Inc, Dec (prefix)
  Postfix,    // op: Inc, Dec
  Binary,     // op: arithmetic, comparison, logic, bitwise
  Assign,     // op: Assign or a compound assignment
  Ternary, Comma,
  Call,       // name(args): user or built-in function
  Construct,  // type(args): vector/matrix/scalar/struct/array constructor
  Member,     // kids[0].name: struct field or swizzle
  Index,      // kids[0][kids[1]]
  Length,     // kids[0].length()
};

struct Expr {
  ExprKind kind;
  SourceLoc loc;
  Operator op = Operator::None;
  std::string name;   // identifier, function, field or swizzle
  uint32_t int_value = 0;
  float float_value = 0;
  TypeSpec type;      // Construct
  std::vector<ExprPtr> kids;
};

enum class Qualifier { None, Const, Uniform, In, Out, InOut };

struct Declarator {
  std::string name;
  SourceLoc loc;
  bool is_array = false;
  std::shared_ptr<Expr> array_size;  // null with is_array: size from the initializer
  ExprPtr init;
};

enum class StmtKind { Block, Expr, Decl, If, For, While, DoWhile, Break, Continue, Return, Discard,
                      Switch, Case, Default, Empty };

struct Stmt {
  StmtKind kind;
  SourceLoc loc;
  ExprPtr expr;                 // Expr, Return value, If/While/DoWhile/For condition, Switch, Case
  ExprPtr step;                 // For
  StmtPtr init;                 // For
  StmtPtr then_branch, else_branch;  // If; then_branch is the loop body for loops
  std::vector<StmtPtr> body;    // Block, Switch
  // Decl
  Qualifier qualifier = Qualifier::None;
  TypeSpec type;
  std::vector<Declarator> decls;
  bool precise = false;         // `precise` (GLSL ES 3.20 / GLSL 4.00): strict floating point
                                // for what the variables' values are computed from
  // Loops: from `#pragma shadetrace loop_max N` / `loop_class ...` lines before them.
  int loop_max = 0;
  LoopClassOverride loop_class = LoopClassOverride::Auto;
};

struct StructField {
  TypeSpec type;
  std::string name;
  SourceLoc loc;
};
struct StructDecl {
  std::string name;
  SourceLoc loc;
  std::vector<StructField> fields;
};

struct Param {
  TypeSpec type;
  std::string name;  // may be empty in a prototype
  SourceLoc loc;
  Qualifier qualifier = Qualifier::In;  // In, Out or InOut
  bool is_const = false;
};

struct FunctionDecl {
  TypeSpec return_type;
  std::string name;
  SourceLoc loc;
  std::vector<Param> params;
  StmtPtr body;  // null for a prototype
};

// A global item in source order.
struct GlobalItem {
  enum class Kind { Struct, Function, Variable } kind;
  size_t index;  // into TranslationUnit::structs / functions / variables
};

struct BlackBoxPragma {
  std::string function;
  SourceLoc loc;
};

struct TranslationUnit {
  std::vector<StructDecl> structs;
  std::vector<FunctionDecl> functions;
  std::vector<Stmt> variables;  // Decl statements at global scope
  std::vector<GlobalItem> items;
  std::vector<BlackBoxPragma> blackboxes;
};

}  // namespace st
