// The syntax tree of one shader, as the parser builds it. Types are still names here;
// the lowering resolves and checks them while it builds the SSA graph.
#pragma once

#include <memory>
#include <string>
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

enum class ExprKind {
  IntLit, UintLit, FloatLit, BoolLit, Ident,
  Unary,      // op: "-", "+", "!", "~", "++", "--" (prefix)
  Postfix,    // op: "++", "--"
  Binary,     // op: arithmetic, comparison, logic, bitwise
  Assign,     // op: "=", "+=", ...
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
  std::string op;     // operator spelling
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
