// The GLSL preprocessor on tokens: #define (object- and function-like, ## pasting), #undef,
// #if/#ifdef/#ifndef/#elif/#else/#endif with integer expressions and `defined`, #error.
// #version, #extension and #line are accepted and ignored; `#pragma shadetrace ...`
// becomes a Tok::Pragma token for the parser, other pragmas are dropped.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "compiler/diagnostics.h"
#include "compiler/lexer.h"

namespace st {

// Predefined: GL_ES = 1, __VERSION__ = 300, GL_FRAGMENT_PRECISION_HIGH = 1, then `defines`.
std::vector<Token> preprocess(const std::vector<Token>& tokens,
                              const std::vector<std::pair<std::string, std::string>>& defines,
                              DiagnosticSink& diags);

}  // namespace st
