#include "compiler/lexer.h"

#include <cctype>

#include "compiler/compile.h"

namespace st {
namespace {

bool ident_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool ident_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
bool digit(char c) { return c >= '0' && c <= '9'; }

// Longest first within each length class.
constexpr std::string_view kPuncts3[] = {"<<=", ">>="};
constexpr std::string_view kPuncts2[] = {"<<", ">>", "<=", ">=", "==", "!=", "&&", "||", "^^", "++",
                                         "--", "+=", "-=", "*=", "/=", "%=", "&=", "|=", "^=", "##"};
constexpr std::string_view kPuncts1 = "+-*/%<>=!&|^~?:;,.()[]{}#";

class Lexer {
 public:
  Lexer(std::string_view src, uint32_t file, DiagnosticSink& diags) : src_(src), file_(file), diags_(diags) {}

  std::vector<Token> run() {
    std::vector<Token> out;
    bool line_start = true;
    while (true) {
      line_start |= skip_space_and_comments();
      if (pos_ >= src_.size()) break;
      Token t;
      t.loc = {file_, line_, col_};
      t.line_start = line_start;
      line_start = false;
      char c = src_[pos_];
      if (ident_start(c)) {
        size_t b = pos_;
        while (pos_ < src_.size() && ident_char(peek())) advance();
        t.kind = Tok::Ident;
        if (pos_ - b > kMaxIdentifierLength) {
          // GLSL ES 3.00 section 3.7; also keeps the "did you mean" search short.
          diags_.error(t.loc, "identifier of " + std::to_string(pos_ - b) + " characters: GLSL ES allows at most " +
                                  std::to_string(kMaxIdentifierLength));
          continue;
        }
        t.text = std::string(src_.substr(b, pos_ - b));
      } else if (digit(c) || (c == '.' && pos_ + 1 < src_.size() && digit(src_[pos_ + 1]))) {
        lex_number(t);
      } else if (!lex_punct(t)) {
        diags_.error(t.loc, std::string("unexpected character '") + printable(c) + "'");
        advance();
        continue;
      }
      out.push_back(std::move(t));
    }
    Token end;
    end.kind = Tok::End;
    end.loc = {file_, line_, col_};
    end.line_start = true;
    out.push_back(end);
    return out;
  }

 private:
  static std::string printable(char c) {
    unsigned char u = static_cast<unsigned char>(c);
    if (u >= 32 && u < 127) return std::string(1, c);
    static const char* hex = "0123456789abcdef";
    return std::string("\\x") + hex[u >> 4] + hex[u & 15];
  }
  char peek(size_t k = 0) const { return pos_ + k < src_.size() ? src_[pos_ + k] : '\0'; }
  void advance() {
    if (src_[pos_] == '\n') {
      ++line_;
      col_ = 1;
    } else {
      ++col_;
    }
    ++pos_;
  }
  // Returns true when a newline was crossed.
  bool skip_space_and_comments() {
    bool newline = false;
    while (pos_ < src_.size()) {
      char c = src_[pos_];
      if (c == '\n') {
        newline = true;
        advance();
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        advance();
      } else if (c == '\\' && (peek(1) == '\n' || (peek(1) == '\r' && peek(2) == '\n'))) {
        advance();  // line continuation: the newline does not end the line
        if (peek() == '\r') advance();
        advance();
      } else if (c == '/' && peek(1) == '/') {
        while (pos_ < src_.size() && src_[pos_] != '\n') {
          if (src_[pos_] == '\\' && peek(1) == '\n') advance();  // continued comment
          advance();
        }
      } else if (c == '/' && peek(1) == '*') {
        SourceLoc start{file_, line_, col_};
        advance();
        advance();
        bool closed = false;
        while (pos_ < src_.size()) {
          if (src_[pos_] == '*' && peek(1) == '/') {
            advance();
            advance();
            closed = true;
            break;
          }
          advance();
        }
        if (!closed) diags_.error(start, "unterminated /* comment");
      } else {
        break;
      }
    }
    return newline;
  }
  void lex_number(Token& t) {
    size_t b = pos_;
    bool is_float = false;
    if (peek() == '0' && (peek(1) == 'x' || peek(1) == 'X')) {
      advance();
      advance();
      while (std::isxdigit(static_cast<unsigned char>(peek()))) advance();
    } else {
      while (digit(peek())) advance();
      if (peek() == '.') {
        is_float = true;
        advance();
        while (digit(peek())) advance();
      }
      if (peek() == 'e' || peek() == 'E') {
        size_t k = 1;
        if (peek(1) == '+' || peek(1) == '-') k = 2;
        if (digit(peek(k))) {
          is_float = true;
          for (size_t i = 0; i < k; ++i) advance();
          while (digit(peek())) advance();
        }
      }
    }
    t.text = std::string(src_.substr(b, pos_ - b));
    if (is_float) {
      t.kind = Tok::Float;
      if (peek() == 'f' || peek() == 'F') advance();
    } else if (peek() == 'u' || peek() == 'U') {
      t.kind = Tok::Uint;
      advance();
    } else if (peek() == 'f' || peek() == 'F') {
      diags_.error(t.loc, "'f' suffix on an integer literal; write '" + t.text + ".0'");
      t.kind = Tok::Float;
      advance();
    } else {
      t.kind = Tok::Int;
    }
    if (ident_char(peek())) {
      SourceLoc l{file_, line_, col_};
      while (ident_char(peek())) advance();
      diags_.error(l, "invalid suffix on numeric literal '" + std::string(src_.substr(b, pos_ - b)) + "'");
    }
  }
  bool lex_punct(Token& t) {
    for (std::string_view p : kPuncts3)
      if (src_.substr(pos_, 3) == p) return take(t, 3);
    for (std::string_view p : kPuncts2)
      if (src_.substr(pos_, 2) == p) return take(t, 2);
    if (kPuncts1.find(src_[pos_]) != std::string_view::npos) return take(t, 1);
    return false;
  }
  bool take(Token& t, size_t n) {
    t.kind = Tok::Punct;
    t.text = std::string(src_.substr(pos_, n));
    for (size_t i = 0; i < n; ++i) advance();
    return true;
  }

  std::string_view src_;
  uint32_t file_;
  DiagnosticSink& diags_;
  size_t pos_ = 0;
  uint32_t line_ = 1, col_ = 1;
};

}  // namespace

std::vector<Token> lex(std::string_view source, uint32_t file_index, DiagnosticSink& diags) {
  return Lexer(source, file_index, diags).run();
}

}  // namespace st
