#include "compiler/types.h"

namespace st {

Type ir_type(Base b) {
  switch (b) {
    case Base::Bool: return Type::Bool;
    case Base::Int: return Type::I32;
    case Base::Uint: return Type::U32;
    case Base::Sampler: return Type::I32;  // a sampler slot holds its channel index
    default: return Type::F32;
  }
}

std::optional<TypeDesc> TypeTable::builtin(std::string_view n) const {
  if (n == "void") return TypeDesc::scalar(Base::Void);
  if (n == "float") return TypeDesc::scalar(Base::Float);
  if (n == "int") return TypeDesc::scalar(Base::Int);
  if (n == "uint") return TypeDesc::scalar(Base::Uint);
  if (n == "bool") return TypeDesc::scalar(Base::Bool);
  if (n == "sampler2D") return TypeDesc::scalar(Base::Sampler);
  if (n.size() == 4 && n.substr(0, 3) == "vec" && n[3] >= '2' && n[3] <= '4')
    return TypeDesc::vec(Base::Float, n[3] - '0');
  if (n.size() == 5 && n.substr(1, 3) == "vec" && n[4] >= '2' && n[4] <= '4') {
    Base b = n[0] == 'i' ? Base::Int : n[0] == 'u' ? Base::Uint : n[0] == 'b' ? Base::Bool : Base::Error;
    if (b != Base::Error) return TypeDesc::vec(b, n[4] - '0');
  }
  if (n == "mat2" || n == "mat2x2") return TypeDesc::mat(2, 2);
  if (n == "mat3" || n == "mat3x3") return TypeDesc::mat(3, 3);
  if (n == "mat4" || n == "mat4x4") return TypeDesc::mat(4, 4);
  return std::nullopt;
}

int TypeTable::add_struct(StructInfo info) {
  info.offsets.clear();
  int off = 0;
  for (auto& [fname, ft] : info.fields) {
    info.offsets.push_back(off);
    off += slot_count(ft);
  }
  info.slots = off;
  structs_.push_back(std::move(info));
  return int(structs_.size() - 1);
}

int TypeTable::find_struct(std::string_view name) const {
  for (size_t i = structs_.size(); i-- > 0;)
    if (structs_[i].name == name) return int(i);
  return -1;
}

int TypeTable::slot_count(const TypeDesc& t) const {
  int per = 0;
  switch (t.base) {
    case Base::Error:
    case Base::Void: per = 0; break;
    case Base::Struct: per = structs_[size_t(t.struct_id)].slots; break;
    default: per = t.rows * t.cols;
  }
  return t.array > 0 ? per * t.array : per;
}

std::string TypeTable::name(const TypeDesc& t) const {
  std::string s;
  TypeDesc e = t.element();
  switch (e.base) {
    case Base::Error: s = "<error>"; break;
    case Base::Void: s = "void"; break;
    case Base::Sampler: s = "sampler2D"; break;
    case Base::Struct: s = structs_[size_t(e.struct_id)].name; break;
    default:
      if (e.cols > 1) {
        s = std::string("mat") + std::to_string(e.cols);
        if (e.rows != e.cols) s += std::string("x") + std::to_string(e.rows);
      } else if (e.rows > 1) {
        s = std::string(e.base == Base::Float ? "" : e.base == Base::Int ? "i" : e.base == Base::Uint ? "u" : "b") +
            std::string("vec") + std::to_string(e.rows);
      } else {
        s = e.base == Base::Float ? "float" : e.base == Base::Int ? "int" : e.base == Base::Uint ? "uint" : "bool";
      }
  }
  if (t.array > 0) s += std::string("[") + std::to_string(t.array) + "]";
  return s;
}

std::string TypeTable::slot_suffix(const TypeDesc& t, int slot) const {
  static const char* kComp = "xyzw";
  if (t.array > 0) {
    TypeDesc e = t.element();
    int per = slot_count(e);
    if (per == 0) return "";
    return std::string("[") + std::to_string(slot / per) + "]" + slot_suffix(e, slot % per);
  }
  if (t.base == Base::Struct) {
    const StructInfo& si = structs_[size_t(t.struct_id)];
    for (size_t f = si.fields.size(); f-- > 0;)
      if (slot >= si.offsets[f]) return "." + si.fields[f].first + slot_suffix(si.fields[f].second, slot - si.offsets[f]);
    return "";
  }
  if (t.cols > 1) return std::string("[") + std::to_string(slot / t.rows) + "]." + kComp[slot % t.rows];
  if (t.rows > 1) return std::string(".") + kComp[slot];
  return "";
}

Base TypeTable::slot_base(const TypeDesc& t, int slot) const {
  if (t.array > 0) {
    TypeDesc e = t.element();
    int per = slot_count(e);
    return per ? slot_base(e, slot % per) : Base::Error;
  }
  if (t.base == Base::Struct) {
    const StructInfo& si = structs_[size_t(t.struct_id)];
    for (size_t f = si.fields.size(); f-- > 0;)
      if (slot >= si.offsets[f]) return slot_base(si.fields[f].second, slot - si.offsets[f]);
    return Base::Error;
  }
  return t.base;
}

bool TypeTable::contains_sampler(const TypeDesc& t) const {
  if (t.base == Base::Sampler) return true;
  if (t.base != Base::Struct) return false;
  for (const auto& f : structs_[size_t(t.struct_id)].fields)
    if (contains_sampler(f.second)) return true;
  return false;
}

}  // namespace st
