// Hand-built Programs for the trace-pass tests: a GraphBuilder over a Program, helpers for
// inputs, outputs, loops and black-box calls, and the front end's initial trace (every
// non-constant node reachable from an output, in program order).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "compiler/interpreter.h"
#include "compiler/ir.h"

namespace st::testing {

class TestProgram {
 public:
  TestProgram() : b(program.graph) { program.graph.files.push_back("test.glsl"); }
  TestProgram(const TestProgram&) = delete;

  NodeId input(const std::string& name, int component, InputKind kind, Type type = Type::F32) {
    program.inputs.push_back(InputSlot{name, component, kind, type});
    return b.input(static_cast<uint32_t>(program.inputs.size() - 1), type);
  }
  NodeId frag_x() { return input("fragCoord", 0, InputKind::FragCoord); }
  NodeId frag_y() { return input("fragCoord", 1, InputKind::FragCoord); }
  NodeId time() { return input("iTime", 0, InputKind::Uniform); }

  NodeId c(float v) { return b.constant_f32(v); }
  NodeId op(Op o, std::initializer_list<NodeId> args, Type t = Type::F32) { return b.make(o, t, args); }
  NodeId add(NodeId x, NodeId y) { return op(Op::Add, {x, y}); }
  NodeId sub(NodeId x, NodeId y) { return op(Op::Sub, {x, y}); }
  NodeId mul(NodeId x, NodeId y) { return op(Op::Mul, {x, y}); }
  NodeId lt(NodeId x, NodeId y) { return op(Op::Lt, {x, y}, Type::Bool); }
  NodeId select(NodeId cond, NodeId x, NodeId y) { return b.make(Op::Select, program.graph[x].type, {cond, x, y}); }

  // Names the next nodes (and puts them on a line) so tests can find them.
  void at(int line, const std::string& name) {
    b.loc = SourceLoc{0, static_cast<uint32_t>(line), 1};
    b.name = name;
  }

  void output(const std::string& name, std::vector<NodeId> components) {
    program.outputs.push_back(Output{name, std::move(components), {}});
  }

  int begin_loop(int iterations, int parent = -1, int parent_iteration = 0) {
    LoopInfo l;
    l.iterations = iterations;
    l.parent = parent;
    l.parent_iteration = parent_iteration;
    program.loops.push_back(l);
    return static_cast<int>(program.loops.size() - 1);
  }
  void in_loop(int loop, int iteration) { b.loop = LoopContext{loop, iteration}; }
  void out_of_loop() { b.loop = LoopContext{}; }

  // Every non-constant node reachable from an output, in node order (what lowering gives).
  void trace_reachable() {
    const Graph& g = program.graph;
    std::vector<bool> reach(g.size(), false);
    for (const Output& o : program.outputs)
      for (NodeId c : o.components) reach[c] = true;
    for (NodeId id = static_cast<NodeId>(g.size()); id-- > 0;)
      if (reach[id])
        for (int k = 0; k < g[id].num_args; ++k) reach[g[id].arg(k)] = true;
    program.trace.clear();
    for (NodeId id = 0; id < g.size(); ++id)
      if (reach[id] && g[id].op != Op::Const) program.trace.push_back(id);
  }

  bool traced(NodeId id) const {
    for (NodeId t : program.trace)
      if (t == id) return true;
    return false;
  }

  // Values of the trace channels at one pixel.
  std::vector<float> trace_values(const std::vector<float>& inputs) const {
    std::vector<Value> in;
    for (float v : inputs) in.push_back(Value::f(v));
    const std::vector<Value> all = interpret(program.graph, in);
    std::vector<float> out;
    for (NodeId t : program.trace) {
      const Node& n = program.graph[t];
      out.push_back(n.type == Type::F32 ? all[t].as_f() : static_cast<float>(all[t].bits));
    }
    return out;
  }

  Program program;
  GraphBuilder b;
};

}  // namespace st::testing
