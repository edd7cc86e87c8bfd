#include "tests/tools/shadertoy_wrap.h"

#include <cctype>
#include <vector>

namespace st::tools {
namespace {

constexpr const char* kPrelude =
    "#version 300 es\n"
    "precision highp float;\n"
    "precision highp int;\n"
    "uniform vec3 iResolution;\n"
    "uniform float iTime;\n"
    "uniform float iTimeDelta;\n"
    "uniform int iFrame;\n"
    "uniform vec4 iMouse;\n"
    "uniform vec3 iChannelResolution[4];\n"
    "uniform sampler2D iChannel0;\n"
    "uniform sampler2D iChannel1;\n"
    "uniform sampler2D iChannel2;\n"
    "uniform sampler2D iChannel3;\n"
    "uniform vec2 st_origin;\n"
    "uniform vec2 st_stride;\n"
    "#line 1\n";

constexpr const char* kEpilogue =
    "\nlayout(location = 0) out vec4 st_frag_color;\n"
    "void main() {\n"
    "  vec4 color = vec4(0.0);\n"
    "  mainImage(color, st_origin + (gl_FragCoord.xy - 0.5) * st_stride + 0.5);\n"
    "  st_frag_color = color;\n"
    "}\n";

bool is_ident_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool is_ident_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

std::vector<std::string> split_lines(std::string_view s) {
  std::vector<std::string> lines;
  size_t start = 0;
  while (start <= s.size()) {
    size_t end = s.find('\n', start);
    if (end == std::string_view::npos) {
      if (start < s.size()) lines.emplace_back(s.substr(start));
      break;
    }
    lines.emplace_back(s.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

std::string_view directive_of(const std::string& line) {
  size_t i = line.find_first_not_of(" \t\r");
  if (i == std::string::npos || line[i] != '#') return {};
  return std::string_view(line).substr(i + 1);
}

bool starts_with_word(std::string_view s, std::string_view word) {
  size_t i = s.find_first_not_of(" \t");
  if (i == std::string_view::npos) return false;
  s = s.substr(i);
  return s.substr(0, word.size()) == word &&
         (s.size() == word.size() || !is_ident_char(s[word.size()]));
}

}  // namespace

WrappedShader wrap_shadertoy_source(std::string_view dialect_source) {
  WrappedShader result;
  std::vector<std::string> lines = split_lines(dialect_source);
  bool in_block_comment = false;
  bool continues_directive = false;  // previous line was a directive ending in '\'
  int brace_depth = 0, paren_depth = 0;
  for (size_t n = 0; n < lines.size(); ++n) {
    std::string& line = lines[n];
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (continues_directive) {
      continues_directive = !line.empty() && line.back() == '\\';
      continue;
    }
    if (!in_block_comment) {
      std::string_view directive = directive_of(line);
      if (directive.data()) {
        continues_directive = !line.empty() && line.back() == '\\';
        if (starts_with_word(directive, "version")) line.clear();
        if (starts_with_word(directive, "pragma") && directive.find("shadetrace") != std::string_view::npos)
          line.clear();
        continue;
      }
    }
    for (size_t i = 0; i < line.size();) {
      if (in_block_comment) {
        size_t end = line.find("*/", i);
        if (end == std::string::npos) break;
        in_block_comment = false;
        i = end + 2;
        continue;
      }
      char c = line[i];
      if (c == '/' && i + 1 < line.size() && line[i + 1] == '/') break;
      if (c == '/' && i + 1 < line.size() && line[i + 1] == '*') {
        in_block_comment = true;
        i += 2;
        continue;
      }
      if (c == '{') ++brace_depth;
      if (c == '}') --brace_depth;
      if (c == '(') ++paren_depth;
      if (c == ')') --paren_depth;
      if (is_ident_start(c)) {
        size_t j = i;
        while (j < line.size() && is_ident_char(line[j])) ++j;
        std::string_view word(line.data() + i, j - i);
        if (brace_depth == 0 && paren_depth == 0) {
          if (word == "out") {
            line.replace(i, 3, "   ");  // a plain global: same columns, same lines
          } else if (word == "in" || word == "inout") {
            result.error = "line " + std::to_string(n + 1) +
                           ": global 'in' variables (renderer-provided per-pixel inputs) "
                           "cannot be rendered by mesa_render";
            return result;
          }
        }
        i = j;
        continue;
      }
      ++i;
    }
  }
  result.fragment_source = kPrelude;
  for (const std::string& line : lines) {
    result.fragment_source += line;
    result.fragment_source += '\n';
  }
  result.fragment_source += kEpilogue;
  return result;
}

}  // namespace st::tools
