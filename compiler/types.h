// Shader-level types (scalars, vectors, matrices, structs, arrays) and how they flatten
// into scalar slots: vectors by component, matrices column-major, structs by field,
// arrays by element.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "compiler/ir.h"

namespace st {

enum class Base : uint8_t { Error, Void, Bool, Int, Uint, Float, Struct, Sampler };

struct TypeDesc {
  Base base = Base::Error;
  uint8_t rows = 1;   // vector size, or matrix rows
  uint8_t cols = 1;   // matrix columns (1 = not a matrix)
  int array = 0;      // element count of a 1-D array, 0 = not an array
  int struct_id = -1;

  static TypeDesc error() { return {}; }
  static TypeDesc scalar(Base b) { return {b, 1, 1, 0, -1}; }
  static TypeDesc vec(Base b, int n) { return {b, uint8_t(n), 1, 0, -1}; }
  static TypeDesc mat(int cols, int rows) { return {Base::Float, uint8_t(rows), uint8_t(cols), 0, -1}; }

  bool ok() const { return base != Base::Error; }
  bool is_array() const { return array > 0; }
  bool is_numeric_base() const { return base == Base::Int || base == Base::Uint || base == Base::Float; }
  bool is_basic() const { return array == 0 && (is_numeric_base() || base == Base::Bool); }
  bool is_scalar() const { return is_basic() && rows == 1 && cols == 1; }
  bool is_vector() const { return is_basic() && rows > 1 && cols == 1; }
  bool is_matrix() const { return is_basic() && cols > 1; }
  bool is_scalar_or_vector() const { return is_basic() && cols == 1; }
  bool is_integer() const { return base == Base::Int || base == Base::Uint; }
  TypeDesc element() const { TypeDesc t = *this; t.array = 0; return t; }
  TypeDesc column() const { return vec(base, rows); }
  TypeDesc component() const { return scalar(base); }
  bool operator==(const TypeDesc&) const = default;
};

Type ir_type(Base b);  // scalar IR type of a basic base (Bool, Int, Uint, Float)

struct StructInfo {
  std::string name;
  std::vector<std::pair<std::string, TypeDesc>> fields;
  std::vector<int> offsets;  // slot offset of each field
  int slots = 0;
};

class TypeTable {
 public:
  std::optional<TypeDesc> builtin(std::string_view name) const;
  int add_struct(StructInfo info);  // computes offsets; returns the struct id
  int find_struct(std::string_view name) const;  // -1 if unknown
  const StructInfo& struct_info(int id) const { return structs_[size_t(id)]; }

  int slot_count(const TypeDesc& t) const;
  std::string name(const TypeDesc& t) const;
  // Suffix naming scalar slot `slot` of a value of type t: ".x", "[2].y", ".albedo.z", "".
  std::string slot_suffix(const TypeDesc& t, int slot) const;
  // The basic scalar base of slot `slot` (for structs and arrays).
  Base slot_base(const TypeDesc& t, int slot) const;
  bool contains_sampler(const TypeDesc& t) const;

 private:
  std::vector<StructInfo> structs_;
};

}  // namespace st
