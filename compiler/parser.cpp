#include "compiler/parser.h"

#include <cstdlib>
#include <unordered_set>

namespace st {

bool is_builtin_type_name(std::string_view n) {
  static const std::unordered_set<std::string_view> kTypes = {
      "void",  "float", "int",   "uint",  "bool",  "vec2",  "vec3",   "vec4",   "ivec2",  "ivec3",
      "ivec4", "uvec2", "uvec3", "uvec4", "bvec2", "bvec3", "bvec4",  "mat2",   "mat3",   "mat4",
      "mat2x2", "mat3x3", "mat4x4", "sampler2D"};
  return kTypes.count(n) != 0;
}

namespace {

bool is_ignored_qualifier(std::string_view n) {
  return n == "highp" || n == "mediump" || n == "lowp" || n == "flat" || n == "smooth" || n == "centroid" ||
         n == "invariant";
}

bool is_reserved_word(std::string_view n) {
  static const std::unordered_set<std::string_view> kWords = {
      "if", "else", "for", "while", "do", "break", "continue", "return", "discard", "switch", "case",
      "default", "struct", "const", "in", "out", "inout", "uniform", "true", "false", "precision"};
  return kWords.count(n) != 0 || is_builtin_type_name(n);
}

struct SyntaxError {};

class Parser {
 public:
  Parser(const std::vector<Token>& toks, DiagnosticSink& diags) : t_(toks), diags_(diags) {}

  TranslationUnit run() {
    while (!at_end()) {
      size_t before = pos_;
      try {
        global_item();
      } catch (const SyntaxError&) {
        recover_global();
      }
      if (pos_ == before) ++pos_;  // never loop without progress
    }
    return std::move(tu_);
  }

 private:
  // ---- token helpers ---------------------------------------------------------------
  const Token& cur() const { return t_[pos_]; }
  const Token& peek(size_t k = 1) const { return t_[std::min(pos_ + k, t_.size() - 1)]; }
  bool at_end() const { return cur().kind == Tok::End; }
  bool is(std::string_view p) const { return cur().is(p); }
  bool accept(std::string_view p) {
    if (is(p)) {
      ++pos_;
      return true;
    }
    return false;
  }
  static std::string describe(const Token& t) {
    if (t.kind == Tok::End) return "end of file";
    return "'" + t.text + "'";
  }
  [[noreturn]] void fail(const std::string& msg) { fail_at(cur().loc, msg); }
  [[noreturn]] void fail_at(SourceLoc loc, const std::string& msg) {
    diags_.error(loc, msg);
    throw SyntaxError{};
  }
  void expect(std::string_view p, const char* context) {
    if (accept(p)) return;
    // A missing ';' is best reported at the end of the previous token.
    if (p == ";" && pos_ > 0) {
      const Token& prev = t_[pos_ - 1];
      SourceLoc l = prev.loc;
      l.col += uint32_t(prev.text.size());
      fail_at(l, std::string("expected ';' ") + context);
    }
    fail(std::string("expected '") + std::string(p) + "' " + context + ", found " + describe(cur()));
  }
  std::string expect_ident(const char* what) {
    if (cur().kind != Tok::Ident || is_reserved_word(cur().text))
      fail(std::string("expected ") + what + ", found " + describe(cur()));
    return t_[pos_++].text;
  }

  struct DepthGuard {
    Parser& p;
    explicit DepthGuard(Parser& parser) : p(parser) {
      if (++p.depth_ > kMaxNestingDepth)
        p.diags_.fatal(p.cur().loc, std::string("nesting too deep (more than ") + std::to_string(kMaxNestingDepth) +
                                        " levels of blocks or expressions)");
    }
    ~DepthGuard() { --p.depth_; }
  };

  // Skips to the end of the current statement: past a ';' at this brace depth, or up to a
  // '}' that closes the enclosing block.
  void recover_statement() {
    int depth = 0;
    while (!at_end()) {
      if (is("{")) ++depth;
      if (is("}")) {
        if (depth == 0) return;
        if (--depth == 0) {
          ++pos_;
          return;
        }
      }
      if (is(";") && depth == 0) {
        ++pos_;
        return;
      }
      ++pos_;
    }
  }
  void recover_global() {
    int depth = 0;
    while (!at_end()) {
      if (is("{")) ++depth;
      if (is("}")) {
        ++pos_;
        if (--depth <= 0) return;
        continue;
      }
      if (is(";") && depth == 0) {
        ++pos_;
        return;
      }
      ++pos_;
    }
  }

  // ---- types -----------------------------------------------------------------------
  // "unknown type 'X'; did you mean 'Y'?", or for a type of GLSL ES 3.00 we do not
  // implement, what it is.
  std::string unknown_type(const std::string& name) const {
    if (name.size() == 6 && name.rfind("mat", 0) == 0 && name[4] == 'x' && name[3] >= '2' && name[3] <= '4' &&
        name[5] >= '2' && name[5] <= '4')
      return "non-square matrix type '" + name + "' is not supported (square matrices mat2, mat3, mat4 are)";
    return "unknown type '" + name + "'" + type_suggestion(name);
  }
  std::string type_suggestion(const std::string& name) const {
    std::vector<std::string> names(struct_names_.begin(), struct_names_.end());
    for (const char* t : {"float", "int", "uint", "bool", "vec2", "vec3", "vec4", "ivec2", "ivec3", "ivec4", "uvec2",
                          "uvec3", "uvec4", "bvec2", "bvec3", "bvec4", "mat2", "mat3", "mat4", "sampler2D"})
      names.emplace_back(t);
    std::string hint = closest_name(name, names);
    return hint.empty() ? std::string() : "; did you mean '" + hint + "'?";
  }
  bool is_type_name(const Token& t) const {
    return t.kind == Tok::Ident && (is_builtin_type_name(t.text) || struct_names_.count(t.text));
  }
  void skip_ignored_qualifiers() {
    while (cur().kind == Tok::Ident && is_ignored_qualifier(cur().text)) ++pos_;
    if (cur().is_ident("layout")) {
      ++pos_;
      expect("(", "after 'layout'");
      while (!at_end() && !is(")")) ++pos_;
      expect(")", "after layout qualifiers");
    }
  }
  // After the type name: optional `[N]` / `[]`.
  TypeSpec type_spec() {
    skip_ignored_qualifiers();
    TypeSpec ts;
    ts.loc = cur().loc;
    if (cur().is_ident("struct")) {
      ts.name = struct_decl();
    } else {
      if (!is_type_name(cur())) {
        if (cur().kind == Tok::Ident && !is_reserved_word(cur().text) && peek().kind == Tok::Ident)
          fail(unknown_type(cur().text));
        fail("expected a type, found " + describe(cur()));
      }
      ts.name = t_[pos_++].text;
    }
    if (is("[")) array_suffix(ts.is_array, ts.array_size);
    return ts;
  }
  void array_suffix(bool& is_array, std::shared_ptr<Expr>& size) {
    SourceLoc l = cur().loc;
    expect("[", "");
    is_array = true;
    if (!is("]")) size = std::shared_ptr<Expr>(assignment().release());
    expect("]", "after array size");
    if (is("[")) fail_at(l, "arrays of arrays are not supported (GLSL ES 3.00)");
  }

  std::string struct_decl() {
    StructDecl sd;
    sd.loc = cur().loc;
    ++pos_;  // struct
    if (cur().kind == Tok::Ident && !is("{")) sd.name = expect_ident("a struct name");
    else sd.name = std::string("__anon_struct") + std::to_string(tu_.structs.size());
    expect("{", "to open the struct body");
    while (!is("}") && !at_end()) {
      TypeSpec ft = type_spec();
      do {
        StructField f;
        f.loc = cur().loc;
        f.name = expect_ident("a field name");
        f.type = ft;
        if (is("[")) {
          if (ft.is_array) fail("arrays of arrays are not supported (GLSL ES 3.00)");
          array_suffix(f.type.is_array, f.type.array_size);
        }
        sd.fields.push_back(std::move(f));
      } while (accept(","));
      expect(";", "after struct field");
    }
    expect("}", "to close the struct body");
    if (sd.fields.empty()) diags_.error(sd.loc, "struct '" + sd.name + "' has no fields");
    struct_names_.insert(sd.name);
    std::string name = sd.name;
    tu_.structs.push_back(std::move(sd));
    tu_.items.push_back({GlobalItem::Kind::Struct, tu_.structs.size() - 1});
    return name;
  }

  // ---- globals ---------------------------------------------------------------------
  void pragma(const Token& p, bool global) {
    std::vector<std::string> words;
    size_t b = 0;
    const std::string& s = p.text;
    while (b < s.size()) {
      size_t e = s.find(' ', b);
      if (e == std::string::npos) e = s.size();
      if (e > b) words.push_back(s.substr(b, e - b));
      b = e + 1;
    }
    if (words.empty()) {
      diags_.error(p.loc, "empty '#pragma shadetrace'; expected loop_max N, loop_class iterative|plain or blackbox NAME");
      return;
    }
    if (words[0] == "blackbox") {
      if (words.size() != 2 || !global) {
        diags_.error(p.loc, global ? "expected '#pragma shadetrace blackbox FUNCTION'"
                                   : "'#pragma shadetrace blackbox' must be at global scope");
        return;
      }
      tu_.blackboxes.push_back({words[1], p.loc});
      return;
    }
    if (words[0] == "loop_max") {
      long n = words.size() == 2 ? std::strtol(words[1].c_str(), nullptr, 10) : 0;
      if (words.size() != 2 || n <= 0 || n > kMaxLoopIterations || std::to_string(n) != words[1]) {
        diags_.error(p.loc, "expected '#pragma shadetrace loop_max N' with 1 <= N <= " +
                                std::to_string(kMaxLoopIterations));
        return;
      }
      pending_loop_max_ = int(n);
      pending_loc_ = p.loc;
      return;
    }
    if (words[0] == "loop_class") {
      if (words.size() != 2 || (words[1] != "iterative" && words[1] != "plain")) {
        diags_.error(p.loc, "expected '#pragma shadetrace loop_class iterative' or '... plain'");
        return;
      }
      pending_class_ = words[1] == "iterative" ? LoopClassOverride::Iterative : LoopClassOverride::Plain;
      pending_loc_ = p.loc;
      return;
    }
    diags_.error(p.loc, "unknown '#pragma shadetrace " + words[0] +
                            "'; expected loop_max, loop_class or blackbox");
  }
  void drop_pending_loop_pragma() {
    if (pending_loop_max_ || pending_class_ != LoopClassOverride::Auto)
      diags_.error(pending_loc_, "'#pragma shadetrace loop_max/loop_class' must come right before a loop");
    pending_loop_max_ = 0;
    pending_class_ = LoopClassOverride::Auto;
  }

  void global_item() {
    if (cur().kind == Tok::Pragma) {
      pragma(t_[pos_++], true);
      return;
    }
    drop_pending_loop_pragma();
    if (accept(";")) return;
    if (cur().is_ident("precision")) {
      while (!at_end() && !is(";")) ++pos_;
      expect(";", "after precision statement");
      return;
    }
    Qualifier q = qualifiers();
    skip_ignored_qualifiers();
    // `struct S { ... };` alone.
    if (cur().is_ident("struct")) {
      TypeSpec ts = type_spec();
      if (accept(";")) return;
      variable_decl(q, std::move(ts), true);
      return;
    }
    TypeSpec ts = type_spec();
    if (cur().kind == Tok::Ident && peek().is("(")) {
      if (q != Qualifier::None && q != Qualifier::Const) fail("unexpected qualifier on a function");
      function_decl(std::move(ts));
      return;
    }
    variable_decl(q, std::move(ts), true);
  }

  // `precise` is a qualifier only where a declaration follows it (another qualifier or a
  // type): GLSL ES 3.00 does not reserve the word, so it stays a valid identifier elsewhere.
  bool precise_qualifier_at(size_t k) const {
    return t_[k].is_ident("precise") && t_[k + 1].kind == Tok::Ident &&
           (is_type_name(t_[k + 1]) || is_ignored_qualifier(t_[k + 1].text) || t_[k + 1].text == "const" ||
            t_[k + 1].text == "struct" || t_[k + 1].text == "uniform" || t_[k + 1].text == "in" ||
            t_[k + 1].text == "out" || t_[k + 1].text == "inout" || t_[k + 1].text == "precise");
  }

  Qualifier qualifiers() {
    Qualifier q = Qualifier::None;
    precise_ = false;
    while (cur().kind == Tok::Ident) {
      if (precise_qualifier_at(pos_)) {
        precise_ = true;
        ++pos_;
        continue;
      }
      const std::string& w = cur().text;
      Qualifier nq = w == "const" ? Qualifier::Const : w == "uniform" ? Qualifier::Uniform
                   : w == "in" ? Qualifier::In : w == "out" ? Qualifier::Out : w == "inout" ? Qualifier::InOut
                   : Qualifier::None;
      if (nq == Qualifier::None) {
        if (is_ignored_qualifier(w)) {
          ++pos_;
          continue;
        }
        break;
      }
      if (q != Qualifier::None) fail("more than one storage qualifier");
      q = nq;
      ++pos_;
    }
    return q;
  }

  void function_decl(TypeSpec ret) {
    FunctionDecl f;
    f.return_type = std::move(ret);
    f.loc = cur().loc;
    f.name = t_[pos_++].text;
    expect("(", "");
    if (cur().is_ident("void") && peek().is(")")) ++pos_;
    while (!is(")") && !at_end()) {
      Param p;
      p.loc = cur().loc;
      while (cur().kind == Tok::Ident) {
        const std::string& w = cur().text;
        if (w == "const") p.is_const = true;
        else if (w == "in") p.qualifier = Qualifier::In;
        else if (w == "out") p.qualifier = Qualifier::Out;
        else if (w == "inout") p.qualifier = Qualifier::InOut;
        else if (!is_ignored_qualifier(w)) break;
        ++pos_;
      }
      p.type = type_spec();
      if (cur().kind == Tok::Ident && !is_reserved_word(cur().text)) {
        p.loc = cur().loc;
        p.name = t_[pos_++].text;
        if (is("[")) {
          if (p.type.is_array) fail("arrays of arrays are not supported (GLSL ES 3.00)");
          array_suffix(p.type.is_array, p.type.array_size);
        }
      }
      f.params.push_back(std::move(p));
      if (!accept(",")) break;
    }
    expect(")", "to close the parameter list");
    if (accept(";")) {
      tu_.functions.push_back(std::move(f));
      tu_.items.push_back({GlobalItem::Kind::Function, tu_.functions.size() - 1});
      return;
    }
    if (!is("{")) fail("expected '{' or ';' after function declaration, found " + describe(cur()));
    f.body = block();
    tu_.functions.push_back(std::move(f));
    tu_.items.push_back({GlobalItem::Kind::Function, tu_.functions.size() - 1});
  }

  // `TYPE a = 1, b[2];` (the type already parsed)
  void variable_decl(Qualifier q, TypeSpec ts, bool global) {
    Stmt s;
    s.kind = StmtKind::Decl;
    s.loc = ts.loc;
    s.qualifier = q;
    s.precise = precise_;
    precise_ = false;
    s.type = std::move(ts);
    do {
      Declarator d;
      d.loc = cur().loc;
      d.name = expect_ident("a variable name");
      if (is("[")) {
        if (s.type.is_array) fail("arrays of arrays are not supported (GLSL ES 3.00)");
        array_suffix(d.is_array, d.array_size);
      }
      if (accept("=")) d.init = assignment();
      s.decls.push_back(std::move(d));
    } while (accept(","));
    expect(";", "after declaration");
    if (global) {
      tu_.variables.push_back(std::move(s));
      tu_.items.push_back({GlobalItem::Kind::Variable, tu_.variables.size() - 1});
    } else {
      decl_out_ = std::make_unique<Stmt>(std::move(s));
    }
  }

  // ---- statements ------------------------------------------------------------------
  StmtPtr make_stmt(StmtKind k, SourceLoc loc) {
    auto s = std::make_unique<Stmt>();
    s->kind = k;
    s->loc = loc;
    return s;
  }

  StmtPtr block() {
    DepthGuard g(*this);
    auto b = make_stmt(StmtKind::Block, cur().loc);
    expect("{", "");
    while (!is("}") && !at_end()) {
      size_t before = pos_;
      try {
        if (StmtPtr s = statement()) b->body.push_back(std::move(s));
      } catch (const SyntaxError&) {
        recover_statement();
      }
      if (pos_ == before) ++pos_;
    }
    if (at_end()) fail_at(b->loc, "unterminated block: missing '}'");
    ++pos_;
    return b;
  }

  bool starts_declaration() const {
    size_t k = pos_;
    while (t_[k].kind == Tok::Ident &&
           (t_[k].text == "const" || is_ignored_qualifier(t_[k].text) || precise_qualifier_at(k)))
      ++k;
    if (t_[k].is_ident("struct")) return true;
    if (!is_type_name(t_[k])) return k != pos_;
    ++k;
    if (t_[k].kind == Tok::Ident) return true;
    if (t_[k].is("[")) {  // `float[3] a` is a declaration, `float[3](...)` an expression
      int depth = 0;
      for (; t_[k].kind != Tok::End; ++k) {
        if (t_[k].is("[")) ++depth;
        if (t_[k].is("]") && --depth == 0) break;
      }
      return t_[k].kind != Tok::End && t_[k + 1].kind == Tok::Ident;  // an unclosed `[` runs to the end
    }
    return false;
  }

  StmtPtr local_declaration() {
    Qualifier q = qualifiers();
    if (q != Qualifier::None && q != Qualifier::Const)
      fail("only 'const' is allowed on a local variable");
    TypeSpec ts = type_spec();
    if (accept(";")) return make_stmt(StmtKind::Empty, ts.loc);  // local struct definition
    variable_decl(q, std::move(ts), false);
    return std::move(decl_out_);
  }

  StmtPtr statement() {
    DepthGuard g(*this);
    while (cur().kind == Tok::Pragma) pragma(t_[pos_++], false);
    const Token& t = cur();
    bool is_loop = t.is_ident("for") || t.is_ident("while") || t.is_ident("do");
    if (!is_loop) drop_pending_loop_pragma();
    if (is("{")) return block();
    if (accept(";")) return make_stmt(StmtKind::Empty, t.loc);
    if (t.kind == Tok::Ident) {
      const std::string& w = t.text;
      if (w == "if") return if_statement();
      if (is_loop) {
        int max = pending_loop_max_;
        LoopClassOverride cls = pending_class_;
        pending_loop_max_ = 0;
        pending_class_ = LoopClassOverride::Auto;
        StmtPtr s = w == "for" ? for_statement() : w == "while" ? while_statement() : do_statement();
        s->loop_max = max;
        s->loop_class = cls;
        return s;
      }
      if (w == "break" || w == "continue" || w == "discard") {
        ++pos_;
        auto s = make_stmt(w == "break" ? StmtKind::Break : w == "continue" ? StmtKind::Continue : StmtKind::Discard,
                           t.loc);
        expect(";", ("after '" + w + "'").c_str());
        return s;
      }
      if (w == "return") {
        ++pos_;
        auto s = make_stmt(StmtKind::Return, t.loc);
        if (!is(";")) s->expr = expression();
        expect(";", "after return");
        return s;
      }
      if (w == "switch") return switch_statement();
      if (w == "case" || w == "default") {
        ++pos_;
        auto s = make_stmt(w == "case" ? StmtKind::Case : StmtKind::Default, t.loc);
        if (w == "case") s->expr = expression();
        expect(":", ("after '" + w + "'").c_str());
        return s;
      }
      if (w == "precision") {  // precision statements are accepted in any scope and ignored
        while (!at_end() && !is(";")) ++pos_;
        expect(";", "after precision statement");
        return make_stmt(StmtKind::Empty, t.loc);
      }
      if (w == "else") fail("'else' without a matching 'if'");
      if (starts_declaration()) return local_declaration();
      // `name name` at the start of a statement can only be a declaration with a type we
      // do not know.
      if (!is_reserved_word(w) && peek().kind == Tok::Ident && !is_reserved_word(peek().text) &&
          (peek(2).is("=") || peek(2).is(";") || peek(2).is(",") || peek(2).is("[")))
        fail(unknown_type(w));
    }
    auto s = make_stmt(StmtKind::Expr, t.loc);
    s->expr = expression();
    expect(";", "after expression");
    return s;
  }

  StmtPtr substatement() {
    // A declaration directly as an if/loop body gets its own scope, so treat it as a block.
    return statement();
  }

  StmtPtr if_statement() {
    auto s = make_stmt(StmtKind::If, cur().loc);
    ++pos_;
    expect("(", "after 'if'");
    s->expr = expression();
    expect(")", "after if condition");
    s->then_branch = substatement();
    if (cur().is_ident("else")) {
      ++pos_;
      s->else_branch = substatement();
    }
    return s;
  }
  StmtPtr for_statement() {
    auto s = make_stmt(StmtKind::For, cur().loc);
    ++pos_;
    expect("(", "after 'for'");
    if (!accept(";")) {
      if (starts_declaration()) {
        s->init = local_declaration();
      } else {
        s->init = make_stmt(StmtKind::Expr, cur().loc);
        s->init->expr = expression();
        expect(";", "after for initializer");
      }
    }
    if (!is(";")) s->expr = expression();
    expect(";", "after for condition");
    if (!is(")")) s->step = expression();
    expect(")", "to close the for header");
    s->then_branch = substatement();
    return s;
  }
  StmtPtr while_statement() {
    auto s = make_stmt(StmtKind::While, cur().loc);
    ++pos_;
    expect("(", "after 'while'");
    s->expr = expression();
    expect(")", "after while condition");
    s->then_branch = substatement();
    return s;
  }
  StmtPtr do_statement() {
    auto s = make_stmt(StmtKind::DoWhile, cur().loc);
    ++pos_;
    s->then_branch = substatement();
    if (!cur().is_ident("while")) fail("expected 'while' after do-loop body, found " + describe(cur()));
    ++pos_;
    expect("(", "after 'while'");
    s->expr = expression();
    expect(")", "after do-while condition");
    expect(";", "after do-while");
    return s;
  }
  StmtPtr switch_statement() {
    auto s = make_stmt(StmtKind::Switch, cur().loc);
    ++pos_;
    expect("(", "after 'switch'");
    s->expr = expression();
    expect(")", "after switch value");
    StmtPtr b = block();
    s->body = std::move(b->body);
    return s;
  }

  // ---- expressions -----------------------------------------------------------------
  ExprPtr make_expr(ExprKind k, SourceLoc loc) {
    auto e = std::make_unique<Expr>();
    e->kind = k;
    e->loc = loc;
    return e;
  }

  ExprPtr expression() {
    ExprPtr e = assignment();
    ChainDepth chain(*this);
    while (is(",")) {
      chain.step();
      auto c = make_expr(ExprKind::Comma, cur().loc);
      ++pos_;
      c->kids.push_back(std::move(e));
      c->kids.push_back(assignment());
      e = std::move(c);
    }
    return e;
  }

  static bool is_assign_op(const Token& t) {
    static const std::unordered_set<std::string_view> ops = {"=", "+=", "-=", "*=", "/=", "%=",
                                                             "<<=", ">>=", "&=", "|=", "^="};
    return t.kind == Tok::Punct && ops.count(t.text);
  }

  ExprPtr assignment() {
    DepthGuard g(*this);
    ExprPtr lhs = conditional();
    if (is_assign_op(cur())) {
      auto a = make_expr(ExprKind::Assign, cur().loc);
      a->op = operator_from_spelling(t_[pos_++].text);
      a->kids.push_back(std::move(lhs));
      a->kids.push_back(assignment());
      return a;
    }
    return lhs;
  }

  ExprPtr conditional() {
    ExprPtr c = binary(1);
    if (is("?")) {
      auto t = make_expr(ExprKind::Ternary, cur().loc);
      ++pos_;
      t->kids.push_back(std::move(c));
      t->kids.push_back(expression());
      expect(":", "in conditional expression");
      t->kids.push_back(assignment());
      return t;
    }
    return c;
  }

  static int precedence(const Token& t) {
    if (t.kind != Tok::Punct) return 0;
    const std::string& s = t.text;
    if (s == "||") return 1;
    if (s == "^^") return 2;
    if (s == "&&") return 3;
    if (s == "|") return 4;
    if (s == "^") return 5;
    if (s == "&") return 6;
    if (s == "==" || s == "!=") return 7;
    if (s == "<" || s == ">" || s == "<=" || s == ">=") return 8;
    if (s == "<<" || s == ">>") return 9;
    if (s == "+" || s == "-") return 10;
    if (s == "*" || s == "/" || s == "%") return 11;
    return 0;
  }

  // Left-deep chains (a + b + c ..., a.x[0].y ..., a, b, c) count toward the nesting
  // limit too: the tree they build is as deep as they are long.
  struct ChainDepth {
    Parser& p;
    int n = 0;
    explicit ChainDepth(Parser& parser) : p(parser) {}
    void step() {
      ++n;
      DepthGuard g(p);  // checks the limit
      ++p.depth_;
    }
    ~ChainDepth() { p.depth_ -= n; }
  };

  ExprPtr binary(int min_prec) {
    ExprPtr lhs = unary();
    ChainDepth chain(*this);
    while (true) {
      int p = precedence(cur());
      if (p < min_prec || p == 0) return lhs;
      chain.step();
      auto b = make_expr(ExprKind::Binary, cur().loc);
      b->op = operator_from_spelling(t_[pos_++].text);
      b->kids.push_back(std::move(lhs));
      b->kids.push_back(binary(p + 1));
      lhs = std::move(b);
    }
  }

  ExprPtr unary() {
    DepthGuard g(*this);
    if (is("-") || is("+") || is("!") || is("~") || is("++") || is("--")) {
      auto u = make_expr(ExprKind::Unary, cur().loc);
      u->op = operator_from_spelling(t_[pos_++].text);
      u->kids.push_back(unary());
      return u;
    }
    return postfix(primary());
  }

  ExprPtr postfix(ExprPtr e) {
    ChainDepth chain(*this);
    while (true) {
      if (is("[") || is(".") || is("++") || is("--")) chain.step();
      if (is("[")) {
        auto ix = make_expr(ExprKind::Index, cur().loc);
        ++pos_;
        ix->kids.push_back(std::move(e));
        ix->kids.push_back(expression());
        expect("]", "after index");
        e = std::move(ix);
      } else if (is(".")) {
        ++pos_;
        SourceLoc l = cur().loc;
        std::string field = expect_ident("a field or swizzle after '.'");
        if (field == "length" && is("(")) {
          ++pos_;
          expect(")", "after 'length('");
          auto len = make_expr(ExprKind::Length, l);
          len->kids.push_back(std::move(e));
          e = std::move(len);
        } else {
          auto m = make_expr(ExprKind::Member, l);
          m->name = field;
          m->kids.push_back(std::move(e));
          e = std::move(m);
        }
      } else if (is("++") || is("--")) {
        auto p = make_expr(ExprKind::Postfix, cur().loc);
        p->op = operator_from_spelling(t_[pos_++].text);
        p->kids.push_back(std::move(e));
        e = std::move(p);
      } else {
        return e;
      }
    }
  }

  void call_args(Expr& call) {
    expect("(", "");
    if (cur().is_ident("void") && peek().is(")")) ++pos_;
    if (!is(")")) {
      do call.kids.push_back(assignment());
      while (accept(","));
    }
    expect(")", "to close the argument list");
  }

  ExprPtr primary() {
    const Token& t = cur();
    switch (t.kind) {
      case Tok::Int:
      case Tok::Uint: {
        auto e = make_expr(t.kind == Tok::Int ? ExprKind::IntLit : ExprKind::UintLit, t.loc);
        errno = 0;
        char* end = nullptr;
        unsigned long long v = std::strtoull(t.text.c_str(), &end, 0);
        bool bad_octal = t.text.size() > 1 && t.text[0] == '0' && t.text[1] != 'x' && t.text[1] != 'X' &&
                         t.text.find_first_of("89") != std::string::npos;
        if (bad_octal || (end && *end)) diags_.error(t.loc, "invalid integer literal '" + t.text + "'");
        else if (errno == ERANGE || v > 0xffffffffull)
          diags_.error(t.loc, "integer literal '" + t.text + "' does not fit in 32 bits");
        e->int_value = static_cast<uint32_t>(v);
        ++pos_;
        return e;
      }
      case Tok::Float: {
        auto e = make_expr(ExprKind::FloatLit, t.loc);
        e->float_value = std::strtof(t.text.c_str(), nullptr);
        ++pos_;
        return e;
      }
      case Tok::Ident: {
        if (t.text == "true" || t.text == "false") {
          auto e = make_expr(ExprKind::BoolLit, t.loc);
          e->int_value = t.text == "true";
          ++pos_;
          return e;
        }
        if (is_type_name(t)) {
          auto e = make_expr(ExprKind::Construct, t.loc);
          e->type.name = t.text;
          e->type.loc = t.loc;
          ++pos_;
          if (is("[")) array_suffix(e->type.is_array, e->type.array_size);
          if (!is("(")) fail("expected '(' after type name '" + t.text + "' in an expression");
          call_args(*e);
          return e;
        }
        if (is_reserved_word(t.text)) fail("expected an expression, found " + describe(t));
        ++pos_;
        if (is("(")) {
          auto e = make_expr(ExprKind::Call, t.loc);
          e->name = t.text;
          call_args(*e);
          return e;
        }
        auto e = make_expr(ExprKind::Ident, t.loc);
        e->name = t.text;
        return e;
      }
      case Tok::Punct:
        if (t.is("(")) {
          ++pos_;
          ExprPtr e = expression();
          expect(")", "to close '('");
          return e;
        }
        break;
      default:
        break;
    }
    fail("expected an expression, found " + describe(t));
  }

  const std::vector<Token>& t_;
  DiagnosticSink& diags_;
  size_t pos_ = 0;
  int depth_ = 0;
  TranslationUnit tu_;
  std::unordered_set<std::string> struct_names_;
  StmtPtr decl_out_;
  bool precise_ = false;  // the last qualifiers() list held `precise`
  int pending_loop_max_ = 0;
  LoopClassOverride pending_class_ = LoopClassOverride::Auto;
  SourceLoc pending_loc_;
};

}  // namespace

TranslationUnit parse(const std::vector<Token>& tokens, DiagnosticSink& diags) {
  return Parser(tokens, diags).run();
}

}  // namespace st
