#include "compiler/interpreter.h"

namespace st {

std::vector<Value> interpret(const Graph& graph, std::span<const Value> inputs,
                             const TextureLookup& texture) {
  std::vector<Value> values(graph.size());
  for (NodeId id = 0; id < graph.size(); ++id) {
    const Node& n = graph[id];
    switch (n.op) {
      case Op::Const: values[id] = Value{n.imm}; break;
      case Op::Input: values[id] = n.imm < inputs.size() ? inputs[n.imm] : Value{}; break;
      case Op::Texture:
        values[id] = texture ? Value::f(texture(texture_channel(n.imm), texture_component(n.imm),
                                                values[n.arg(0)].as_f(), values[n.arg(1)].as_f(),
                                                values[n.arg(2)].as_f(), texture_fetches(n.imm)))
                             : Value::f(0.0f);
        break;
      default: {
        Value a = n.num_args > 0 ? values[n.arg(0)] : Value{};
        Value b = n.num_args > 1 ? values[n.arg(1)] : Value{};
        Value c = n.num_args > 2 ? values[n.arg(2)] : Value{};
        values[id] = eval_op(n.op, n.type, operand_type(graph, n), a, b, c);
      }
    }
  }
  return values;
}

}  // namespace st
