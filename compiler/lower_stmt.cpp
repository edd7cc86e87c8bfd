// Statements: declarations, blocks, if-conversion, loop unrolling with break/continue/
// return masks, switch.
#include <map>
#include <unordered_map>

#include "compiler/scalar_ops.h"

#include "compiler/lowering.h"

namespace st {

NodeId Lowerer::kill_mask() {
  NodeId k = frames_.empty() ? cb(false) : frames_.back().returned;
  size_t base = frames_.empty() ? 0 : frames_.back().breakable_base;
  for (size_t i = breakables_.size(); i-- > base;) {
    k = or_(k, breakables_[i].broken);
    break;
  }
  for (size_t i = breakables_.size(); i-- > base;)
    if (breakables_[i].is_loop) {
      k = or_(k, breakables_[i].continued);
      break;
    }
  return k;
}

void Lowerer::lower_block(const std::vector<StmtPtr>& stmts, bool new_scope) {
  if (new_scope) push_scope();
  NodeId entry = mask_;
  for (const StmtPtr& s : stmts) {
    long before = jumps_;
    lower_stmt(*s);
    if (jumps_ != before) {
      set_mask(and_(entry, not_(kill_mask())));
      scope_mask_.back() = mask_;
    }
  }
  if (new_scope) pop_scope();
}

NodeId Lowerer::cond_value(const Expr& e, const char* what) {
  RValue c = lower(e);
  if (!c.ok()) return cb(false);
  if (!(c.type == TypeDesc::scalar(Base::Bool))) {
    diags_.error(e.loc, std::string(what) + " must be a bool, found '" + tname(c.type) + "'");
    return cb(false);
  }
  return c.s[0];
}

NodeId Lowerer::loop_condition(const Expr& e, std::vector<const Expr*>& operands, std::vector<NodeId>& values) {
  if (e.kind != ExprKind::Binary || e.op != Operator::LogicalAnd) {
    operands.push_back(&e);
    values.push_back(cond_value(e, "loop condition"));
    return values.back();
  }
  // As lower_logical: the right side runs only where the left is true.
  NodeId a = loop_condition(*e.kids[0], operands, values);
  NodeId entry = mask_;
  set_mask(and_(entry, a));
  NodeId b = loop_condition(*e.kids[1], operands, values);
  set_mask(entry);
  at(e.loc);
  return and_(a, b);
}

void Lowerer::lower_stmt(const Stmt& s) {
  at(s.loc);
  size_t saved_first = stmt_first_node_;
  stmt_first_node_ = g().size();
  struct Restore {
    size_t& slot;
    size_t value;
    ~Restore() { slot = value; }
  } restore{stmt_first_node_, saved_first};
  switch (s.kind) {
    case StmtKind::Block: lower_block(s.body, true); return;
    case StmtKind::Expr: lower(*s.expr); return;
    case StmtKind::Decl: lower_decl(s); return;
    case StmtKind::If: lower_if(s); return;
    case StmtKind::For:
    case StmtKind::While:
    case StmtKind::DoWhile: lower_loop(s); return;
    case StmtKind::Switch: lower_switch(s); return;
    case StmtKind::Break:
    case StmtKind::Continue:
    case StmtKind::Return: lower_jump(s); return;
    case StmtKind::Discard:
      diags_.error(s.loc, "'discard' is not supported: every pixel must produce a colour and a full trace");
      return;
    case StmtKind::Case:
    case StmtKind::Default:
      diags_.error(s.loc, std::string("'") + (s.kind == StmtKind::Case ? "case" : "default") + "' outside a switch");
      return;
    case StmtKind::Empty: return;
  }
}

void Lowerer::lower_decl(const Stmt& s) {
  TypeDesc base_type = resolve_type(s.type, true);
  if (!base_type.ok()) {
    for (const Declarator& d : s.decls) declare_poisoned(d.name, d.loc);
    return;
  }
  if (base_type.base == Base::Void) {
    diags_.error(s.type.loc, "variables cannot have type 'void'");
    return;
  }
  for (const Declarator& d : s.decls) {
    TypeDesc t = base_type;
    if (d.is_array) {
      if (d.array_size) {
        int n = const_int(*d.array_size, "array size");
        if (n <= 0) continue;
        t.array = n;
      } else {
        t.array = -1;
      }
    }
    if (types_.contains_sampler(t)) {
      diags_.error(d.loc, "sampler variables must be the uniforms iChannel0-3");
      continue;
    }
    RValue init;
    if (d.init) {
      init = lower(*d.init);
      if (!init.ok()) {
        if (t.array == -1) continue;
        init = zero_value(t);
      } else {
        if (t.array == -1 && init.type.is_array() && init.type.element() == t.element()) t.array = init.type.array;
        if (!(init.type == t)) {
          std::string hint;
          if (t.base == Base::Float && init.type.base == Base::Int && t.rows == init.type.rows)
            hint = " (GLSL ES 3.00 has no implicit int-to-float conversion; write a float literal like 1.0 or use float(...))";
          diags_.error(d.init->loc, "cannot initialize '" + d.name + "' of type '" + tname(t) +
                                        "' with a value of type '" + tname(init.type) + "'" + hint);
          init = zero_value(t.array == -1 ? init.type : t);
          if (t.array == -1) t = init.type;
        }
      }
    } else if (t.array == -1) {
      diags_.error(d.loc, "array size missing");
      continue;
    } else if (s.qualifier == Qualifier::Const) {
      diags_.error(d.loc, "const variable '" + d.name + "' needs an initializer");
      continue;
    }
    Variable v;
    v.name = d.name;
    v.type = t;
    if (s.qualifier == Qualifier::Const) {
      v.kind = VarKind::Const;
      v.read_only = true;
      for (NodeId n : init.s)
        if (!is_const(n)) {
          diags_.error(d.init->loc, "initializer of const '" + d.name + "' is not a constant expression");
          break;
        }
    }
    v.slots = d.init ? init.s : zero_value(t).s;
    v.precise = s.precise;
    if (v.precise) program_.precise_values.insert(program_.precise_values.end(), v.slots.begin(), v.slots.end());
    name_new_nodes(v.slots, 0, v.name, t);
    name_statement_temporaries(v.name);
    declare(std::move(v), d.loc);
  }
}

void Lowerer::lower_if(const Stmt& s) {
  NodeId c = cond_value(*s.expr, "if condition");
  NodeId entry = mask_;
  set_mask(and_(entry, c));
  push_scope();
  lower_stmt(*s.then_branch);
  pop_scope();
  if (s.else_branch) {
    set_mask(and_(entry, not_(c)));
    push_scope();
    lower_stmt(*s.else_branch);
    pop_scope();
  }
  set_mask(entry);
}

void Lowerer::lower_jump(const Stmt& s) {
  if (frames_.empty()) {
    diags_.error(s.loc, "jump statement outside a function");
    return;
  }
  // Lower the returned value before taking references: it may inline calls.
  RValue v;
  if (s.kind == StmtKind::Return && s.expr) v = lower(*s.expr);
  Frame& f = frames_.back();
  if (s.kind == StmtKind::Return) {
    if (s.expr) {
      if (f.ret.base == Base::Void) {
        diags_.error(s.loc, "void function '" + f.fn->name + "' cannot return a value");
      } else if (v.ok()) {
        if (!(v.type == f.ret)) {
          diags_.error(s.expr->loc, "function '" + f.fn->name + "' returns '" + tname(f.ret) +
                                        "', but this returns '" + tname(v.type) + "'");
        } else {
          at(s.loc);
          // A return at the function's top level before any other return decides the value
          // for every calling lane: no select needed.
          bool first_top_level = is_false(f.returned) && scope_mask_[f.scope_base] == mask_;
          for (size_t k = 0; k < v.s.size(); ++k)
            f.ret_slots[k] = is_true(mask_) || first_top_level ? v.s[k] : merge_(mask_, v.s[k], f.ret_slots[k]);
        }
      }
    } else if (f.ret.base != Base::Void) {
      diags_.error(s.loc, "function '" + f.fn->name + "' must return a value of type '" + tname(f.ret) + "'");
    }
    f.returned = or_(f.returned, mask_);
  } else {
    bool is_break = s.kind == StmtKind::Break;
    Breakable* target = nullptr;
    for (size_t i = breakables_.size(); i-- > f.breakable_base;)
      if (is_break || breakables_[i].is_loop) {
        target = &breakables_[i];
        break;
      }
    if (!target) {
      diags_.error(s.loc, is_break ? "'break' outside a loop or switch" : "'continue' outside a loop");
      return;
    }
    NodeId& flag = is_break ? target->broken : target->continued;
    flag = or_(flag, mask_);
  }
  ++jumps_;
  set_mask(cb(false));
}

void Lowerer::lower_loop(const Stmt& s) {
  push_scope();
  size_t loop_scope = scope_mask_.size() - 1;
  if (s.init) lower_stmt(*s.init);
  NodeId entry = mask_;
  bool literal_forever = !s.expr || (s.expr->kind == ExprKind::BoolLit && s.expr->int_value);
  if (s.kind == StmtKind::DoWhile) literal_forever = s.expr->kind == ExprKind::BoolLit && s.expr->int_value;
  if (literal_forever && !s.loop_max) {
    diags_.error(s.loc, "loop has no bound the compiler can unroll; add '#pragma shadetrace loop_max N' before it");
    pop_scope();
    return;
  }
  int loop_id = int(program_.loops.size());
  {
    LoopInfo li;
    li.loc = s.loc;
    li.parent = current_loop_;
    li.parent_iteration = current_iteration_;
    li.override_class = s.loop_class;
    program_.loops.push_back(std::move(li));
  }
  int saved_loop = current_loop_, saved_iter = current_iteration_;
  LoopContext saved_ctx = builder_.loop;
  breakables_.push_back(Breakable{true, cb(false), cb(false)});
  size_t breakable_index = breakables_.size() - 1;

  // Values of every variable visible before the loop, to find the loop-carried ones.
  size_t nvars = vars_.size();
  std::vector<std::vector<NodeId>> before(nvars);
  for (size_t v = 0; v < nvars; ++v)
    if (vars_[v].kind != VarKind::Input && vars_[v].kind != VarKind::Const) before[v] = vars_[v].slots;
  std::map<std::pair<size_t, size_t>, std::vector<NodeId>> carried;

  std::vector<NodeId> active_masks;
  NodeId run = entry;
  std::unordered_set<NodeId> truths;  // nodes true wherever the loop still runs
  for (int k = 0;; ++k) {
    const long errors_before_iteration = diags_.errors_raised();
    current_loop_ = loop_id;
    current_iteration_ = k;
    builder_.loop = {loop_id, k};
    if (s.loop_max && k >= s.loop_max) {
      // Capped: the lanes still running check the condition once more, as GLSL does before
      // it leaves or goes on (its side effects, `++i`, happen); the check is the last
      // iteration's.
      if (s.expr && k > 0) {
        builder_.loop = {loop_id, k - 1};
        set_mask(run);
        lower(*s.expr);
      }
      break;
    }
    if (k >= kMaxLoopIterations) {
      diags_.error(s.loc, std::string("loop runs more than ") + std::to_string(kMaxLoopIterations) +
                              " iterations (the unroll limit); add '#pragma shadetrace loop_max N' to cap it");
      break;
    }
    if (++total_iterations_ > kMaxTotalIterations)
      diags_.fatal(s.loc, std::string("unrolled loops exceed ") + std::to_string(kMaxTotalIterations) +
                              " iterations in total (the unroll limit)");
    // What this iteration starts from: an iteration whose condition is constant true and
    // that leaves every variable and the run mask as it found them repeats forever.
    const NodeId run_at_start = run;
    std::vector<std::vector<NodeId>> slots_at_start;
    if (!s.loop_max) {
      slots_at_start.resize(nvars);
      for (size_t v = 0; v < nvars; ++v)
        if (!before[v].empty()) slots_at_start[v] = vars_[v].slots;
    }
    set_mask(run);
    scope_mask_[loop_scope] = run;
    for (std::vector<NodeId> todo{run}; !todo.empty();) {
      NodeId t = todo.back();
      todo.pop_back();
      if (!truths.insert(t).second) continue;
      if (g()[t].op == Op::And) todo.insert(todo.end(), {g()[t].arg(0), g()[t].arg(1)});
    }
    NodeId c = cb(true);
    const bool condition_checked = s.expr && !(s.kind == StmtKind::DoWhile && k == 0);
    if (condition_checked) {
      std::vector<const Expr*> operands;
      std::vector<NodeId> values;
      bool counted = false;
      c = loop_condition(*s.expr, operands, values);
      if (!is_const(c))
        if (std::optional<uint32_t> v = value_assuming(c, truths)) c = cb(*v != 0);
      // A condition that mixes data with a counter (`n < 64 && dot(z, z) < 4.0`): where the
      // loop still runs, an operand of its && chain that is a compile-time constant (the
      // counter's test) bounds the loop, which ends once that operand is false. The others
      // decide per lane which iterations run.
      if (!is_const(c) && values.size() > 1) {
        NodeId rest = cb(true);
        for (size_t i = 0; i < values.size(); ++i) {
          NodeId v = values[i];
          if (!is_const(v))
            if (std::optional<uint32_t> known = value_assuming(v, truths)) v = cb(*known != 0);
          counted |= is_const(v) && operands[i]->kind != ExprKind::BoolLit;
          rest = and_(rest, v);
        }
        c = rest;
      }
      // A function checked on its own has placeholder arguments: a bound that comes from
      // a parameter is unknown there, so the body is checked once instead.
      if (!is_const(c) && !s.loop_max && check_only_) {
        if (k >= 1) break;
        c = cb(true);
      }
      if (!is_const(c) && !s.loop_max && !counted) {
        diags_.error(s.expr->loc,
                     "loop condition is not a compile-time constant and bounds no counter; add '#pragma shadetrace "
                     "loop_max N' before the loop to unroll it at most N times");
        break;
      }
    }
    NodeId active = and_(run, c);
    if (is_false(active)) break;
    active_masks.push_back(is_true(active) ? kNoNode : active);
    program_.loops[size_t(loop_id)].active.push_back(is_true(active) ? kNoNode : active);
    breakables_[breakable_index].continued = cb(false);
    set_mask(active);
    scope_mask_[loop_scope] = active;
    push_scope();
    if (s.then_branch->kind == StmtKind::Block) lower_block(s.then_branch->body, false);
    else lower_stmt(*s.then_branch);
    pop_scope();
    NodeId returned = frames_.empty() ? cb(false) : frames_.back().returned;
    run = and_(active, not_(or_(breakables_[breakable_index].broken, returned)));
    set_mask(run);
    scope_mask_[loop_scope] = run;
    if (s.step) lower(*s.step);
    // An iteration that did not compile (its condition, body or step) is not unrolled again:
    // the errors are reported once, and a step that does not compile never ends the loop,
    // which would otherwise be unrolled to the limit (seconds) only to repeat them.
    if (diags_.errors_raised() != errors_before_iteration) break;
    if (!s.loop_max && condition_checked && is_true(c) && run == run_at_start) {
      bool changed = false;
      for (size_t v = 0; v < nvars && !changed; ++v) changed = !before[v].empty() && vars_[v].slots != slots_at_start[v];
      if (!changed) {
        diags_.error(s.loc, "loop never ends: its condition is true in every iteration and an iteration changes "
                            "nothing (a counter that is never stepped?)");
        break;
      }
    }
    // Record the carried variables' values at the end of this iteration.
    for (size_t v = 0; v < nvars; ++v) {
      if (before[v].empty()) continue;
      const std::vector<NodeId>& cur = vars_[v].slots;
      for (size_t slot = 0; slot < cur.size(); ++slot) {
        auto key = std::make_pair(v, slot);
        auto it = carried.find(key);
        if (it != carried.end()) {
          it->second.push_back(cur[slot]);
        } else if (cur[slot] != before[v][slot]) {
          std::vector<NodeId> hist(size_t(k), before[v][slot]);
          hist.push_back(cur[slot]);
          carried.emplace(key, std::move(hist));
        }
      }
    }
  }
  LoopInfo& li = program_.loops[size_t(loop_id)];
  li.iterations = int(li.active.size());
  for (auto& [key, after] : carried) {
    // A value that is a compile-time constant in every iteration (a counter) carries nothing.
    bool all_const = is_const(before[key.first][key.second]);
    for (NodeId a : after) all_const &= is_const(a);
    if (all_const) continue;
    CarriedValue cv;
    const Variable& var = vars_[key.first];
    cv.name = var.name + types_.slot_suffix(var.type, int(key.second));
    cv.before = before[key.first][key.second];
    cv.after = std::move(after);
    li.carried.push_back(std::move(cv));
  }
  breakables_.pop_back();
  current_loop_ = saved_loop;
  current_iteration_ = saved_iter;
  builder_.loop = saved_ctx;
  NodeId returned = frames_.empty() ? cb(false) : frames_.back().returned;
  set_mask(and_(entry, not_(returned)));
  pop_scope();
}

std::optional<uint32_t> Lowerer::value_assuming(NodeId root, const std::unordered_set<NodeId>& truths) {
  std::unordered_map<NodeId, std::optional<uint32_t>> memo;
  int budget = 20000;
  auto eval = [&](auto&& self, NodeId n, int depth) -> std::optional<uint32_t> {
    if (truths.count(n)) return 1u;
    const Node& node = g()[n];
    if (node.op == Op::Const) return node.imm;
    if (node.op == Op::Input || node.op == Op::Texture || depth > 200 || --budget < 0) return std::nullopt;
    auto it = memo.find(n);
    if (it != memo.end()) return it->second;
    std::optional<uint32_t> r;
    if (node.op == Op::Select) {
      std::optional<uint32_t> c = self(self, node.arg(0), depth + 1);
      if (c) {
        r = self(self, *c ? node.arg(1) : node.arg(2), depth + 1);
      } else {
        auto a = self(self, node.arg(1), depth + 1);
        auto b = self(self, node.arg(2), depth + 1);
        if (a && b && *a == *b) r = a;
      }
    } else if (node.op == Op::And || node.op == Op::Or) {
      auto a = self(self, node.arg(0), depth + 1);
      auto b = self(self, node.arg(1), depth + 1);
      uint32_t absorbing = node.op == Op::And ? 0u : 1u;
      if ((a && (*a != 0) == bool(absorbing)) || (b && (*b != 0) == bool(absorbing))) r = absorbing;
      else if (a && b) r = absorbing ^ 1u;
    } else {
      Value v[3];
      bool ok = true;
      for (int i = 0; i < node.num_args && ok; ++i) {
        auto a = self(self, node.arg(i), depth + 1);
        if (a) v[i] = Value{*a};
        else ok = false;
      }
      if (ok) r = eval_op(node.op, node.type, operand_type(g(), node), v[0], v[1], v[2]).bits;
    }
    memo[n] = r;
    return r;
  };
  return eval(eval, root, 0);
}

void Lowerer::lower_switch(const Stmt& s) {
  RValue sel = lower(*s.expr);
  if (sel.ok() && !(sel.type.is_scalar() && sel.type.is_integer())) {
    diags_.error(s.expr->loc, "switch value must be an int or uint, found '" + tname(sel.type) + "'");
    sel = error_value();
  }
  NodeId entry = mask_;
  breakables_.push_back(Breakable{false, cb(false), cb(false)});
  size_t index = breakables_.size() - 1;
  // Labels first: `default` matches when no label does.
  std::vector<NodeId> label_eq;
  std::vector<int64_t> labels;
  std::vector<NodeId> stmt_match(s.body.size(), kNoNode);
  bool seen_default = false;
  for (size_t i = 0; i < s.body.size(); ++i) {
    const Stmt& st = *s.body[i];
    if (st.kind == StmtKind::Case) {
      RValue l = lower(*st.expr);
      if (!l.ok() || !sel.ok()) continue;
      if (!(l.type == sel.type)) {
        diags_.error(st.expr->loc, "case label of type '" + tname(l.type) + "' in a switch on '" + tname(sel.type) + "'");
        continue;
      }
      if (!is_const(l.s[0])) {
        diags_.error(st.expr->loc, "case label must be a constant expression");
        continue;
      }
      int64_t value = g()[l.s[0]].imm;
      for (int64_t other : labels)
        if (other == value) diags_.error(st.expr->loc, "duplicate case label");
      labels.push_back(value);
      at(st.loc);
      NodeId eq = mk(Op::Eq, Type::Bool, {sel.s[0], l.s[0]});
      label_eq.push_back(eq);
      stmt_match[i] = eq;
    } else if (st.kind == StmtKind::Default) {
      if (seen_default) diags_.error(st.loc, "more than one 'default' in a switch");
      seen_default = true;
    }
  }
  NodeId none_matches = cb(true);
  for (NodeId eq : label_eq) none_matches = and_(none_matches, not_(eq));
  NodeId matched = cb(false);
  push_scope();
  for (size_t i = 0; i < s.body.size(); ++i) {
    const Stmt& st = *s.body[i];
    if (st.kind == StmtKind::Case || st.kind == StmtKind::Default) {
      if (st.kind == StmtKind::Case && stmt_match[i] != kNoNode) matched = or_(matched, stmt_match[i]);
      if (st.kind == StmtKind::Default) matched = or_(matched, none_matches);
      set_mask(and_(and_(entry, matched), not_(kill_mask())));
      scope_mask_.back() = mask_;
      continue;
    }
    if (i == 0) diags_.error(st.loc, "statement before the first 'case' of a switch");
    long before = jumps_;
    lower_stmt(st);
    if (jumps_ != before) {
      set_mask(and_(and_(entry, matched), not_(kill_mask())));
      scope_mask_.back() = mask_;
    }
  }
  pop_scope();
  breakables_.pop_back();
  (void)index;
  set_mask(and_(entry, not_(kill_mask())));
}

}  // namespace st
