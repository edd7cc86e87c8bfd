#include "compiler/preprocessor.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <limits>
#include <unordered_map>
#include <unordered_set>

namespace st {
namespace {

struct Macro {
  bool function_like = false;
  std::vector<std::string> params;
  std::vector<Token> body;
};

// One #if group: whether some branch was taken already, whether we are in the taken one.
struct Conditional {
  SourceLoc loc;
  bool parent_active = true;
  bool any_taken = false;
  bool active = false;
  bool seen_else = false;
};

class Preprocessor {
 public:
  Preprocessor(const std::vector<Token>& in, DiagnosticSink& diags) : in_(in), diags_(diags) {}

  void define_text(const std::string& name, const std::string& value) {
    Macro m;
    DiagnosticSink scratch("<define>", value, 1000);
    std::vector<Token> toks = lex(value, 0, scratch);
    toks.pop_back();
    m.body = std::move(toks);
    macros_[name] = std::move(m);
  }

  std::vector<Token> run() {
    while (pos_ < in_.size() && in_[pos_].kind != Tok::End) {
      const Token& t = in_[pos_];
      if (t.line_start && t.is("#")) {
        directive();
        continue;
      }
      if (!active()) {
        ++pos_;
        continue;
      }
      std::vector<Token> expanded;
      expand_one_from_input(expanded);
      for (Token& e : expanded) emit(std::move(e));
    }
    for (const Conditional& c : conds_) diags_.error(c.loc, "unterminated #if (missing #endif)");
    Token end = in_.back();
    out_.push_back(end);
    return std::move(out_);
  }

 private:
  bool active() const { return conds_.empty() || conds_.back().active; }

  void emit(Token t) {
    if (out_.size() >= kMaxMacroExpansion)
      diags_.fatal(t.loc, "the shader is more than " + std::to_string(kMaxMacroExpansion) +
                              " tokens long after preprocessing (macro expansion produces more than that, or the "
                              "source itself is that long)");
    out_.push_back(std::move(t));
  }

  // Tokens of the directive line starting at pos_ ('#'); advances past the line.
  std::vector<Token> take_line() {
    std::vector<Token> line;
    ++pos_;
    while (pos_ < in_.size() && in_[pos_].kind != Tok::End && !in_[pos_].line_start) line.push_back(in_[pos_++]);
    return line;
  }

  void directive() {
    SourceLoc hash_loc = in_[pos_].loc;
    std::vector<Token> line = take_line();
    if (line.empty()) return;  // null directive
    const Token& d = line[0];
    std::string name = d.kind == Tok::Ident ? d.text : "";
    std::vector<Token> rest(line.begin() + 1, line.end());
    if (name == "if" || name == "ifdef" || name == "ifndef") {
      if (conds_.size() >= size_t(kMaxNestingDepth)) diags_.fatal(d.loc, "#if nesting too deep");
      Conditional c;
      c.loc = hash_loc;
      c.parent_active = active();
      bool value = false;
      if (c.parent_active) {
        if (name == "if") {
          value = eval_condition(rest, d.loc);
        } else {
          if (rest.empty() || rest[0].kind != Tok::Ident) {
            diags_.error(d.loc, "#" + name + " needs a macro name");
          } else {
            value = macros_.count(rest[0].text) != 0;
            if (name == "ifndef") value = !value;
          }
        }
      }
      c.active = c.parent_active && value;
      c.any_taken = c.active;
      conds_.push_back(c);
      return;
    }
    if (name == "elif" || name == "else" || name == "endif") {
      if (conds_.empty()) {
        diags_.error(d.loc, "#" + name + " without #if");
        return;
      }
      Conditional& c = conds_.back();
      if (name == "endif") {
        conds_.pop_back();
        return;
      }
      if (c.seen_else) {
        diags_.error(d.loc, "#" + name + " after #else");
        return;
      }
      if (name == "else") {
        c.seen_else = true;
        c.active = c.parent_active && !c.any_taken;
      } else {
        bool v = c.parent_active && !c.any_taken && eval_condition(rest, d.loc);
        c.active = v;
      }
      c.any_taken |= c.active;
      return;
    }
    if (!active()) return;
    if (name == "define") return define(rest, d.loc);
    if (name == "undef") {
      if (rest.empty() || rest[0].kind != Tok::Ident) diags_.error(d.loc, "#undef needs a macro name");
      else macros_.erase(rest[0].text);
      return;
    }
    if (name == "error") {
      std::string msg;
      for (const Token& t : rest) {
        if (!msg.empty()) msg += ' ';
        msg += t.text;
      }
      diags_.error(hash_loc, "#error " + msg);
      return;
    }
    if (name == "pragma") {
      if (!rest.empty() && rest[0].is_ident("shadetrace")) {
        Token p;
        p.kind = Tok::Pragma;
        p.loc = hash_loc;
        p.line_start = true;
        for (size_t i = 1; i < rest.size(); ++i) {
          if (i > 1) p.text += ' ';
          p.text += rest[i].text;
        }
        emit(std::move(p));
      }
      return;
    }
    if (name == "version" || name == "extension" || name == "line") return;
    diags_.error(d.loc, "unknown preprocessor directive '#" + d.text + "'");
  }

  void define(const std::vector<Token>& rest, SourceLoc loc) {
    if (rest.empty() || rest[0].kind != Tok::Ident) {
      diags_.error(loc, "#define needs a macro name");
      return;
    }
    Macro m;
    size_t i = 1;
    const Token& name = rest[0];
    // Function-like only when '(' follows the name without a space.
    if (rest.size() > 1 && rest[1].is("(") && rest[1].loc.line == name.loc.line &&
        rest[1].loc.col == name.loc.col + name.text.size()) {
      m.function_like = true;
      i = 2;
      bool closed = false;
      while (i < rest.size()) {
        if (rest[i].is(")")) {
          closed = true;
          ++i;
          break;
        }
        if (rest[i].kind != Tok::Ident) {
          diags_.error(rest[i].loc, "expected a macro parameter name");
          return;
        }
        m.params.push_back(rest[i].text);
        ++i;
        if (i < rest.size() && rest[i].is(",")) ++i;
      }
      if (!closed) {
        diags_.error(name.loc, "missing ')' in macro parameter list");
        return;
      }
    }
    m.body.assign(rest.begin() + long(i), rest.end());
    macros_[name.text] = std::move(m);
  }

  // ---- macro expansion -------------------------------------------------------------

  // A cursor over tokens to expand; reading past its end may continue in the source
  // (function-like invocations whose arguments follow the expansion).
  struct Cursor {
    const std::vector<Token>* toks;
    size_t i = 0;
  };

  void expand_one_from_input(std::vector<Token>& out) {
    const Token& t = in_[pos_];
    if (t.kind == Tok::Ident) {
      auto it = macros_.find(t.text);
      if (it != macros_.end()) {
        const Macro& m = it->second;
        if (!m.function_like) {
          ++pos_;
          std::unordered_set<std::string> hidden{t.text};
          substitute_and_expand(m, {}, t.loc, hidden, out, 0);
          // An expansion ending in a function-like macro name takes its arguments from
          // the text that follows (`#define R rot` then `R(x)`).
          for (int guard = 0; guard < 64 && !out.empty() && out.back().kind == Tok::Ident &&
                              pos_ < in_.size() && in_[pos_].is("(");
               ++guard) {
            auto fm = macros_.find(out.back().text);
            if (fm == macros_.end() || !fm->second.function_like) break;
            SourceLoc loc = out.back().loc;
            out.pop_back();
            ++pos_;
            std::vector<std::vector<Token>> args;
            if (!collect_args_from_input(args, loc)) return;
            std::unordered_set<std::string> h{fm->first};
            invoke(fm->second, fm->first, args, loc, h, out, 0);
          }
          return;
        }
        // Function-like: only an invocation when '(' follows (possibly on a later line).
        if (pos_ + 1 < in_.size() && in_[pos_ + 1].is("(")) {
          SourceLoc loc = t.loc;
          pos_ += 2;
          std::vector<std::vector<Token>> args;
          if (!collect_args_from_input(args, loc)) return;
          std::unordered_set<std::string> hidden{t.text};
          invoke(m, it->first, args, loc, hidden, out, 0);
          return;
        }
      }
    }
    out.push_back(t);
    ++pos_;
  }

  bool collect_args_from_input(std::vector<std::vector<Token>>& args, SourceLoc loc) {
    int depth = 0;
    args.emplace_back();
    while (true) {
      if (pos_ >= in_.size() || in_[pos_].kind == Tok::End) {
        diags_.error(loc, "unterminated macro invocation");
        return false;
      }
      const Token& t = in_[pos_];
      if (t.line_start && t.is("#")) {
        diags_.error(t.loc, "preprocessor directive inside macro arguments");
        return false;
      }
      ++pos_;
      if (t.is("(")) ++depth;
      if (t.is(")")) {
        if (depth == 0) break;
        --depth;
      }
      if (t.is(",") && depth == 0) {
        args.emplace_back();
        continue;
      }
      args.back().push_back(t);
    }
    return true;
  }

  void invoke(const Macro& m, const std::string& name, std::vector<std::vector<Token>>& args, SourceLoc loc,
              std::unordered_set<std::string>& hidden, std::vector<Token>& out, int depth) {
    if (args.size() == 1 && args[0].empty() && m.params.empty()) args.clear();
    if (args.size() != m.params.size()) {
      diags_.error(loc, "macro '" + name + std::string("' takes ") + std::to_string(m.params.size()) + " argument" +
                            (m.params.size() == 1 ? "" : "s") + std::string(", ") + std::to_string(args.size()) + " given");
      return;
    }
    substitute_and_expand(m, args, loc, hidden, out, depth);
  }

  void substitute_and_expand(const Macro& m, const std::vector<std::vector<Token>>& args, SourceLoc loc,
                             std::unordered_set<std::string>& hidden, std::vector<Token>& out, int depth) {
    if (depth > 256) diags_.fatal(loc, "macro expansion nested too deeply (recursive macro?)");
    // Arguments are fully expanded before substitution, except next to ##.
    std::vector<Token> body;
    for (size_t i = 0; i < m.body.size(); ++i) {
      const Token& b = m.body[i];
      int p = param_index(m, b);
      bool next_paste = i + 1 < m.body.size() && m.body[i + 1].is("##");
      bool prev_paste = i > 0 && m.body[i - 1].is("##");
      if (p >= 0) {
        if (next_paste || prev_paste) {
          for (const Token& a : args[size_t(p)]) body.push_back(a);
        } else {
          std::vector<Token> expanded;
          expand_list(args[size_t(p)], hidden, expanded, depth + 1);
          body.insert(body.end(), expanded.begin(), expanded.end());
        }
      } else {
        body.push_back(b);
      }
    }
    // Token pasting.
    std::vector<Token> pasted;
    for (size_t i = 0; i < body.size(); ++i) {
      if (body[i].is("##") && !pasted.empty() && i + 1 < body.size()) {
        Token& left = pasted.back();
        left.text += body[i + 1].text;
        if (left.kind == Tok::Punct) left.kind = Tok::Ident;
        ++i;
        continue;
      }
      pasted.push_back(body[i]);
    }
    for (Token& t : pasted) {
      t.loc = loc;  // diagnostics and trace provenance point at the invocation
      t.line_start = false;
    }
    expand_list(pasted, hidden, out, depth + 1);
  }

  static int param_index(const Macro& m, const Token& t) {
    if (t.kind != Tok::Ident) return -1;
    for (size_t i = 0; i < m.params.size(); ++i)
      if (m.params[i] == t.text) return int(i);
    return -1;
  }

  // Expands a token list (rescanning), with `hidden` macros not expanded again.
  void expand_list(const std::vector<Token>& toks, std::unordered_set<std::string>& hidden,
                   std::vector<Token>& out, int depth) {
    for (size_t i = 0; i < toks.size(); ++i) {
      const Token& t = toks[i];
      if (out.size() > kMaxMacroExpansion)
        diags_.fatal(t.loc, std::string("macro expansion produces more than ") + std::to_string(kMaxMacroExpansion) + " tokens");
      auto it = t.kind == Tok::Ident && !hidden.count(t.text) ? macros_.find(t.text) : macros_.end();
      if (it == macros_.end()) {
        out.push_back(t);
        continue;
      }
      const Macro& m = it->second;
      if (!m.function_like) {
        hidden.insert(it->first);
        substitute_and_expand(m, {}, t.loc, hidden, out, depth);
        hidden.erase(it->first);
        continue;
      }
      if (i + 1 >= toks.size() || !toks[i + 1].is("(")) {
        out.push_back(t);
        continue;
      }
      std::vector<std::vector<Token>> args(1);
      int d = 0;
      size_t j = i + 2;
      bool closed = false;
      for (; j < toks.size(); ++j) {
        if (toks[j].is("(")) ++d;
        if (toks[j].is(")")) {
          if (d == 0) {
            closed = true;
            break;
          }
          --d;
        }
        if (toks[j].is(",") && d == 0) {
          args.emplace_back();
          continue;
        }
        args.back().push_back(toks[j]);
      }
      if (!closed) {
        diags_.error(t.loc, "unterminated invocation of macro '" + t.text + "'");
        return;
      }
      std::string name = it->first;
      hidden.insert(name);
      invoke(m, name, args, t.loc, hidden, out, depth);
      hidden.erase(name);
      i = j;
    }
  }

  // ---- #if expressions -------------------------------------------------------------

  bool eval_condition(const std::vector<Token>& rest, SourceLoc loc) {
    // Resolve `defined X` / `defined(X)` before expansion.
    std::vector<Token> pre;
    for (size_t i = 0; i < rest.size(); ++i) {
      if (rest[i].is_ident("defined")) {
        size_t j = i + 1;
        bool paren = j < rest.size() && rest[j].is("(");
        if (paren) ++j;
        if (j >= rest.size() || rest[j].kind != Tok::Ident) {
          diags_.error(rest[i].loc, "'defined' needs a macro name");
          return false;
        }
        Token v = rest[j];
        v.kind = Tok::Int;
        v.text = macros_.count(rest[j].text) ? "1" : "0";
        if (paren) {
          ++j;
          if (j >= rest.size() || !rest[j].is(")")) {
            diags_.error(rest[i].loc, "missing ')' after 'defined'");
            return false;
          }
        }
        pre.push_back(v);
        i = j;
        continue;
      }
      pre.push_back(rest[i]);
    }
    std::unordered_set<std::string> hidden;
    expr_.clear();
    expand_list(pre, hidden, expr_, 0);
    if (expr_.empty()) {
      diags_.error(loc, "#if with no expression");
      return false;
    }
    ei_ = 0;
    expr_ok_ = true;
    long v = cond_expr(0);
    if (expr_ok_ && ei_ < expr_.size()) {
      diags_.error(expr_[ei_].loc, "unexpected '" + expr_[ei_].text + "' in #if expression");
      return false;
    }
    return expr_ok_ && v != 0;
  }

  const Token* et() const { return ei_ < expr_.size() ? &expr_[ei_] : nullptr; }
  bool eat(std::string_view p) {
    if (et() && et()->is(p)) {
      ++ei_;
      return true;
    }
    return false;
  }
  void expr_error(const std::string& msg) {
    if (expr_ok_) diags_.error(et() ? et()->loc : (expr_.empty() ? SourceLoc{} : expr_.back().loc), msg);
    expr_ok_ = false;
  }

  long cond_expr(int depth) {
    if (depth > kMaxNestingDepth) {
      expr_error("#if expression nested too deeply");
      return 0;
    }
    long c = binary(0, depth);
    if (eat("?")) {
      long a = cond_expr(depth + 1);
      if (!eat(":")) expr_error("expected ':' in #if expression");
      long b = cond_expr(depth + 1);
      return c ? a : b;
    }
    return c;
  }

  static int prec(const Token& t) {
    if (t.kind != Tok::Punct) return -1;
    static const std::unordered_map<std::string, int> p = {
        {"||", 1}, {"&&", 2}, {"|", 3},  {"^", 4},  {"&", 5},  {"==", 6}, {"!=", 6}, {"<", 7},  {">", 7},
        {"<=", 7}, {">=", 7}, {"<<", 8}, {">>", 8}, {"+", 9},  {"-", 9},  {"*", 10}, {"/", 10}, {"%", 10}};
    auto it = p.find(t.text);
    return it == p.end() ? -1 : it->second;
  }

  long binary(int min_prec, int depth) {
    long lhs = unary(depth);
    while (expr_ok_ && et() && prec(*et()) >= std::max(min_prec, 1)) {
      std::string op = et()->text;
      int p = prec(*et());
      ++ei_;
      long rhs = binary(p + 1, depth + 1);
      if (op == "||") lhs = lhs || rhs;
      else if (op == "&&") lhs = lhs && rhs;
      else if (op == "|") lhs |= rhs;
      else if (op == "^") lhs ^= rhs;
      else if (op == "&") lhs &= rhs;
      else if (op == "==") lhs = lhs == rhs;
      else if (op == "!=") lhs = lhs != rhs;
      else if (op == "<") lhs = lhs < rhs;
      else if (op == ">") lhs = lhs > rhs;
      else if (op == "<=") lhs = lhs <= rhs;
      else if (op == ">=") lhs = lhs >= rhs;
      else if (op == "<<") lhs = (rhs >= 0 && rhs < 63) ? long(static_cast<unsigned long>(lhs) << rhs) : 0;
      else if (op == ">>") lhs = (rhs >= 0 && rhs < 63) ? lhs >> rhs : 0;
      else if (op == "+") lhs = long(static_cast<unsigned long>(lhs) + static_cast<unsigned long>(rhs));
      else if (op == "-") lhs = long(static_cast<unsigned long>(lhs) - static_cast<unsigned long>(rhs));
      else if (op == "*") lhs = long(static_cast<unsigned long>(lhs) * static_cast<unsigned long>(rhs));
      else if (op == "/" || op == "%") {
        if (rhs == 0) {
          expr_error("division by zero in #if expression");
          return 0;
        }
        if (lhs == std::numeric_limits<long>::min() && rhs == -1) lhs = 0;
        else lhs = op == "/" ? lhs / rhs : lhs % rhs;
      }
    }
    return lhs;
  }

  long unary(int depth) {
    if (depth > kMaxNestingDepth) {
      expr_error("#if expression nested too deeply");
      return 0;
    }
    const Token* t = et();
    if (!t) {
      expr_error("incomplete #if expression");
      return 0;
    }
    if (eat("!")) return !unary(depth + 1);
    if (eat("~")) return ~unary(depth + 1);
    if (eat("-")) return long(0ul - static_cast<unsigned long>(unary(depth + 1)));
    if (eat("+")) return unary(depth + 1);
    if (eat("(")) {
      long v = cond_expr(depth + 1);
      if (!eat(")")) expr_error("expected ')' in #if expression");
      return v;
    }
    if (t->kind == Tok::Int || t->kind == Tok::Uint) {
      ++ei_;
      return std::strtol(t->text.c_str(), nullptr, 0);
    }
    if (t->kind == Tok::Ident) {  // an undefined identifier is 0, as in C
      ++ei_;
      return 0;
    }
    expr_error("unexpected '" + t->text + "' in #if expression");
    return 0;
  }

  const std::vector<Token>& in_;
  DiagnosticSink& diags_;
  size_t pos_ = 0;
  std::vector<Token> out_;
  std::unordered_map<std::string, Macro> macros_;
  std::vector<Conditional> conds_;
  std::vector<Token> expr_;
  size_t ei_ = 0;
  bool expr_ok_ = true;
};

}  // namespace

std::vector<Token> preprocess(const std::vector<Token>& tokens,
                              const std::vector<std::pair<std::string, std::string>>& defines,
                              DiagnosticSink& diags) {
  Preprocessor pp(tokens, diags);
  pp.define_text("GL_ES", "1");
  pp.define_text("__VERSION__", "300");
  pp.define_text("GL_FRAGMENT_PRECISION_HIGH", "1");
  for (const auto& [name, value] : defines) {
    // -D NAME[=VALUE] from a command line: NAME must be an identifier (-D '=1' names nothing).
    bool identifier = !name.empty() && !std::isdigit(static_cast<unsigned char>(name[0]));
    for (char c : name) identifier = identifier && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
    if (!identifier) diags.fatal({0, 0, 0}, "-D '" + name + "': a macro name must be an identifier");
    pp.define_text(name, value.empty() ? "1" : value);
  }
  return pp.run();
}

}  // namespace st
