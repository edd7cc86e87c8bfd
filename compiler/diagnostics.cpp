#include "compiler/diagnostics.h"

#include <algorithm>
#include <cstdlib>

namespace st {

DiagnosticSink::DiagnosticSink(std::string file, std::string_view source, int max_errors)
    : file_(std::move(file)), max_errors_(std::max(1, max_errors)) {
  size_t start = 0;
  for (size_t i = 0; i <= source.size(); ++i) {
    if (i == source.size() || source[i] == '\n') {
      std::string_view line = source.substr(start, i - start);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      lines_.emplace_back(line);
      start = i + 1;
    }
  }
}

void DiagnosticSink::add(Diagnostic::Severity sev, SourceLoc loc, std::string message) {
  if (sev == Diagnostic::Severity::Error) ++errors_raised_;
  for (const Diagnostic& d : diags_)
    if (d.severity == sev && d.line == int(loc.line) && d.col == int(loc.col) && d.message == message)
      return;
  Diagnostic d;
  d.severity = sev;
  d.file = file_;
  d.line = int(loc.line);
  d.col = int(loc.col);
  d.message = std::move(message);
  if (loc.line >= 1 && loc.line <= lines_.size()) d.source_line = lines_[loc.line - 1];
  diags_.push_back(std::move(d));
  if (sev == Diagnostic::Severity::Error) ++errors_;
}

void DiagnosticSink::error(SourceLoc loc, std::string message) {
  size_t before = diags_.size();
  add(Diagnostic::Severity::Error, loc, std::move(message));
  if (diags_.size() != before && errors_ >= max_errors_) {
    Diagnostic d;
    d.severity = Diagnostic::Severity::Note;
    d.file = file_;
    d.message = std::string("too many errors (") + std::to_string(errors_) + "), stopping";
    diags_.push_back(std::move(d));
    throw CompileAbort{};
  }
}

void DiagnosticSink::warning(SourceLoc loc, std::string message) {
  add(Diagnostic::Severity::Warning, loc, std::move(message));
}

void DiagnosticSink::fatal(SourceLoc loc, std::string message) {
  add(Diagnostic::Severity::Error, loc, std::move(message));
  throw CompileAbort{};
}

int edit_distance(std::string_view a, std::string_view b) {
  std::vector<int> prev2(b.size() + 1), prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = int(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = int(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      int sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
      // Adjacent transposition counts as one edit ("lenght" -> "length").
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
    }
    prev2 = prev;
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string closest_name(std::string_view name, const std::vector<std::string>& candidates) {
  int limit = std::max<int>(1, int(name.size()) / 3);
  std::string best;
  int best_d = limit + 1;
  for (const std::string& c : candidates) {
    if (c == name || c.empty()) continue;
    // The distance is at least the difference in length: skip the quadratic work.
    if (std::abs(int(c.size()) - int(name.size())) > limit) continue;
    int d = edit_distance(name, c);
    if (d < best_d || (d == best_d && c < best)) {
      best_d = d;
      best = c;
    }
  }
  return best_d <= limit ? best : std::string();
}

}  // namespace st
