#include "compiler/graph_text.h"

#include <bit>
#include <cstdio>

namespace st {
namespace {

std::string ref(NodeId id) { return id == kNoNode ? std::string("-") : std::string("%") + std::to_string(id); }

std::string const_text(const Node& n) {
  char buf[64];
  switch (n.type) {
    case Type::F32:
      std::snprintf(buf, sizeof buf, "%.9g", double(std::bit_cast<float>(n.imm)));
      return buf;
    case Type::I32: return std::to_string(int32_t(n.imm));
    case Type::U32: return std::to_string(n.imm) + "u";
    case Type::Bool: return n.imm ? "true" : "false";
  }
  return "?";
}

const char* kind_text(InputKind k) {
  switch (k) {
    case InputKind::Uniform: return "uniform";
    case InputKind::FragCoord: return "fragcoord";
    case InputKind::PerPixel: return "perpixel";
    case InputKind::QuadParity: return "quadparity";
  }
  return "?";
}

std::string escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    if (c == '"' || c == '\\') r += '\\';
    r += c;
  }
  return r;
}

}  // namespace

std::string node_to_text(const Graph& g, NodeId id) {
  const Node& n = g[id];
  std::string s = ref(id) + " = " + std::string(type_name(n.type)) + " " + std::string(op_name(n.op));
  if (n.op == Op::Const) {
    s += " " + const_text(n);
  } else if (n.op == Op::Input) {
    s += std::string(" ") + std::to_string(n.imm);
  } else {
    for (int i = 0; i < n.num_args; ++i) s += (i ? ", " : " ") + ref(n.arg(i));
    if (n.op == Op::Texture)
      s += std::string(texture_fetches(n.imm) ? " [fetch ch " : " [ch ") + std::to_string(texture_channel(n.imm)) + "." +
           "rgba"[texture_component(n.imm)] + "]";
  }
  bool meta = n.name || n.loc.line || n.loop.loop >= 0 || n.guard != kNoNode || n.blackbox >= 0;
  if (meta && n.op != Op::Const) {
    s += " ;";
    if (n.name) s += " \"" + escape(g.strings[n.name]) + "\"";
    if (n.loc.line) s += std::string(" @") + std::to_string(n.loc.line) + std::string(":") + std::to_string(n.loc.col);
    if (n.loop.loop >= 0) s += std::string(" loop ") + std::to_string(n.loop.loop) + std::string("#") + std::to_string(n.loop.iteration);
    if (n.guard != kNoNode) s += " guard " + ref(n.guard);
    if (n.blackbox >= 0) s += std::string(" bb ") + std::to_string(n.blackbox);
  }
  return s;
}

std::string graph_to_text(const Program& p) {
  std::string s;
  for (size_t i = 0; i < p.inputs.size(); ++i) {
    const InputSlot& in = p.inputs[i];
    s += std::string("input ") + std::to_string(i) + " " + in.name + std::string(".") + std::to_string(in.component) + " " +
         kind_text(in.kind) + " " + std::string(type_name(in.type)) + "\n";
  }
  for (NodeId id = 0; id < p.graph.size(); ++id) s += node_to_text(p.graph, id) + "\n";
  for (const Output& o : p.outputs) {
    s += "output " + o.name;
    for (NodeId c : o.components) s += " " + ref(c);
    s += "\n";
  }
  for (size_t l = 0; l < p.loops.size(); ++l) {
    const LoopInfo& li = p.loops[l];
    const char* cls = li.override_class == LoopClassOverride::Iterative ? "iterative"
                      : li.override_class == LoopClassOverride::Plain   ? "plain"
                                                                         : "auto";
    s += std::string("loop ") + std::to_string(l) + std::string(" @") + std::to_string(li.loc.line) + std::string(":") + std::to_string(li.loc.col) +
         std::string(" parent ") + std::to_string(li.parent) + std::string("#") + std::to_string(li.parent_iteration) + " iterations " +
         std::to_string(li.iterations) + " class " + cls + "\n  active";
    for (NodeId a : li.active) s += " " + ref(a);
    s += "\n";
    for (const CarriedValue& cv : li.carried) {
      s += "  carried " + cv.name + " before " + ref(cv.before) + " after";
      for (NodeId a : cv.after) s += " " + ref(a);
      if (cv.used_after_loop) s += " used_after_loop";
      s += "\n";
    }
  }
  for (size_t b = 0; b < p.blackbox_calls.size(); ++b) {
    const BlackBoxCall& bc = p.blackbox_calls[b];
    s += std::string("blackbox ") + std::to_string(b) + " " + bc.function + std::string(" @") + std::to_string(bc.loc.line) + ":" +
         std::to_string(bc.loc.col) + " returns";
    for (NodeId r : bc.returns) s += " " + ref(r);
    s += "\n";
  }
  s += std::string("trace ") + std::to_string(p.trace.size());
  for (NodeId t : p.trace) s += " " + ref(t);
  s += "\n";
  return s;
}

std::string graph_to_dot(const Program& p) {
  const Graph& g = p.graph;
  std::string s = "digraph shader {\n  rankdir=TB;\n  node [shape=box, fontname=\"monospace\", fontsize=10];\n";
  for (NodeId id = 0; id < g.size(); ++id) {
    const Node& n = g[id];
    std::string label = std::string("%") + std::to_string(id) + " " + std::string(op_name(n.op));
    if (n.op == Op::Const) label += " " + const_text(n);
    if (n.op == Op::Input && n.imm < p.inputs.size())
      label += " " + p.inputs[n.imm].name + std::string(".") + std::to_string(p.inputs[n.imm].component);
    if (n.name) label += "\\n" + escape(g.strings[n.name]);
    s += std::string("  n") + std::to_string(id) + " [label=\"" + label + "\"";
    if (n.op == Op::Const) s += ", style=dotted";
    if (n.op == Op::Input) s += ", shape=ellipse";
    s += "];\n";
    for (int i = 0; i < n.num_args; ++i) s += std::string("  n") + std::to_string(n.arg(i)) + std::string(" -> n") + std::to_string(id) + ";\n";
  }
  for (const Output& o : p.outputs)
    for (size_t c = 0; c < o.components.size(); ++c) {
      std::string out = "out_" + o.name + std::string("_") + std::to_string(c);
      s += "  " + out + " [label=\"" + escape(o.name) + std::string("[") + std::to_string(c) + "]\", shape=doubleoctagon];\n";
      if (o.components[c] != kNoNode) s += std::string("  n") + std::to_string(o.components[c]) + " -> " + out + ";\n";
    }
  s += "}\n";
  return s;
}

}  // namespace st
