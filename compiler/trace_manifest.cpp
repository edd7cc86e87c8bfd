#include "compiler/trace_manifest.h"

#include <sstream>
#include <stdexcept>

namespace st {

std::vector<TraceChannel> trace_manifest(const Program& program) {
  const Graph& g = program.graph;
  std::vector<TraceChannel> out;
  out.reserve(program.trace.size());
  for (size_t i = 0; i < program.trace.size(); ++i) {
    const NodeId id = program.trace[i];
    const Node& n = g[id];
    TraceChannel c;
    c.index = static_cast<int>(i);
    c.node = id;
    const std::string& file = n.loc.file < g.files.size() ? g.files[n.loc.file] : std::string("?");
    c.source = file + ":" + std::to_string(n.loc.line) + ":" + std::to_string(n.loc.col);
    c.variable = g.name_of(id);
    c.op = std::string(op_name(n.op));
    c.loop = n.loop.loop;
    c.iteration = n.loop.iteration;
    if (c.loop >= 0 && static_cast<size_t>(c.loop) < program.loops.size()) {
      switch (program.loops[static_cast<size_t>(c.loop)].trace_class) {
        case LoopClassOverride::Iterative: c.loop_class = "iterative"; break;
        case LoopClassOverride::Plain: c.loop_class = "plain"; break;
        case LoopClassOverride::Auto: break;  // not classified (loop-class pass not run)
      }
    }
    out.push_back(std::move(c));
  }
  return out;
}

std::string format_manifest(const std::vector<TraceChannel>& channels) {
  std::ostringstream os;
  for (const TraceChannel& c : channels)
    os << c.index << '\t' << c.source << '\t' << c.variable << '\t' << c.op << '\t' << c.loop << '\t'
       << c.iteration << '\t' << c.loop_class << '\n';
  return os.str();
}

std::vector<TraceChannel> parse_manifest(const std::string& text) {
  std::vector<TraceChannel> out;
  std::istringstream is(text);
  std::string line;
  int line_no = 0;
  while (std::getline(is, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<std::string> f;
    size_t start = 0;
    for (;;) {
      size_t tab = line.find('\t', start);
      f.push_back(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
      if (tab == std::string::npos) break;
      start = tab + 1;
    }
    if (f.size() != 7)
      throw std::runtime_error("trace manifest line " + std::to_string(line_no) + ": expected 7 fields, got " +
                               std::to_string(f.size()));
    TraceChannel c;
    try {
      c.index = std::stoi(f[0]);
      c.loop = std::stoi(f[4]);
      c.iteration = std::stoi(f[5]);
    } catch (const std::exception&) {
      throw std::runtime_error("trace manifest line " + std::to_string(line_no) + ": bad number");
    }
    c.source = f[1];
    c.variable = f[2];
    c.op = f[3];
    c.loop_class = f[6];
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace st
