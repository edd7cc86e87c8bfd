// Splits shader source into tokens (comments and line continuations removed). Each token
// knows whether it starts a line, which is what the preprocessor's directives need.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "compiler/diagnostics.h"
#include "compiler/ir.h"

namespace st {

enum class Tok : uint8_t {
  End,      // end of input (always the last token)
  Ident,    // identifiers and keywords
  Int,      // integer literal without suffix (decimal, octal or hex)
  Uint,     // integer literal with u/U suffix (text without the suffix)
  Float,    // floating literal (text without an f/F suffix)
  Punct,    // operators and punctuation, longest match: "<<=", "++", "{", ...
  Pragma,   // `#pragma shadetrace ...` from the preprocessor; text = words after "shadetrace"
};

struct Token {
  Tok kind = Tok::End;
  std::string text;
  SourceLoc loc;
  bool line_start = false;  // first token on its source line

  bool is(std::string_view punct) const { return kind == Tok::Punct && text == punct; }
  bool is_ident(std::string_view word) const { return kind == Tok::Ident && text == word; }
};

// Bad characters are reported and skipped; the result always ends with a Tok::End token.
std::vector<Token> lex(std::string_view source, uint32_t file_index, DiagnosticSink& diags);

}  // namespace st
