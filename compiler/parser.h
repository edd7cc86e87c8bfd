// Recursive-descent parser for the GLSL subset. Reports syntax errors with recovery
// (skips to the next ';' or '}' and goes on), so one run shows many errors.
#pragma once

#include <vector>

#include "compiler/ast.h"
#include "compiler/diagnostics.h"
#include "compiler/lexer.h"

namespace st {

TranslationUnit parse(const std::vector<Token>& tokens, DiagnosticSink& diags);

// Whether `name` is a built-in type keyword (float, vec3, mat4, sampler2D, ...).
bool is_builtin_type_name(std::string_view name);

}  // namespace st
