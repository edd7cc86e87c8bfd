// shadec simplify SHADER --budget F -o OUT.glsl: a cheaper shader that looks as much like the
// original as the search can make it (apps/lib/simplify/simplify.h), written as GLSL with
// the settings file beside it so that it renders with the original's cameras.
//
// Nothing is written unless the search reaches the budget; every file is written whole
// (apps/lib/atomic_file.h). The Pareto table (--pareto) is written either way: it is what
// tells a user how far the budget was.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/cli.h"
#include "apps/lib/image/plot.h"
#include "apps/lib/learn/shader_setup.h"
#include "apps/lib/load_shader.h"
#include "apps/lib/shader_settings.h"
#include "apps/lib/simplify/graph_edit.h"
#include "apps/lib/simplify/simplify.h"
#include "apps/shadec/commands.h"
#include "compiler/glsl_emit.h"

namespace st {

namespace {

namespace fs = std::filesystem;

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}
std::string general(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// The comment block of an emitted variant: where it came from, what it costs, what it holds.
std::vector<std::string> describe(const std::string& shader, const SimplifyResult& r, const VariantPoint& p) {
  const VariantPoint& full = r.path.front();
  std::vector<std::string> lines{
      "Simplified from " + fs::path(shader).filename().string() + " by shadec simplify.",
      "Estimated cost " + fixed(p.cost_fraction, 3) + " of the original; render time " +
          fixed(full.seconds > 0 ? p.seconds / full.seconds : 1, 3) + " of it (measured);",
      "against the original on the validation cameras: MSE " + general(p.mse) + ", mean FLIP " + general(p.flip) + ".",
      "Edits, in the order the search took them:"};
  for (size_t i : p.edits) lines.push_back("  - " + r.candidates[i].label);
  if (p.edits.empty()) lines.push_back("  (none)");
  return lines;
}

// The original's settings, pointing at `shader_out`, every path made relative to its folder.
std::string settings_for(const ShaderSettings& settings, const fs::path& shader_out) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(read_file(settings.json_path));
  const fs::path from = fs::absolute(settings.json_path).parent_path();
  const fs::path to = fs::absolute(shader_out).parent_path();
  auto rebase = [&](nlohmann::ordered_json& v) { v = fs::relative(fs::weakly_canonical(from / v.get<std::string>()), to).generic_string(); };
  j["shader"] = shader_out.filename().string();
  j.erase("simplified");
  j.erase("reference_trace_length");  // lengths of the original's trace, not of this shader's
  if (j.contains("textures"))
    for (auto& [key, path] : j["textures"].items()) rebase(path);
  if (j.contains("geometry") && j["geometry"].contains("file")) rebase(j["geometry"]["file"]);
  return j.dump(2) + "\n";
}

void write_pareto(const std::string& path, const std::string& shader, const std::string& versus, const SimplifyResult& r) {
  const double base_seconds = r.path.front().seconds;
  std::ostringstream tsv;
  tsv << "step\tcost_fraction\ttime_fraction\tmse\tflip\tnodes\tedit\n";
  auto row = [&](const std::string& step, const VariantPoint& p, const std::string& edit) {
    tsv << step << '\t' << fixed(p.cost_fraction, 4) << '\t' << fixed(base_seconds > 0 ? p.seconds / base_seconds : 1, 4)
        << '\t' << general(p.mse) << '\t' << general(p.flip) << '\t' << p.nodes << '\t' << edit << '\n';
  };
  for (size_t s = 0; s < r.path.size(); ++s)
    row(std::to_string(s), r.path[s], s == 0 ? "(original)" : r.candidates[r.path[s].changed].label);
  if (r.compared) row("versus", *r.compared, "(" + fs::path(versus).filename().string() + ")");
  write_file_atomic(path, tsv.str());

  // Error against cost, estimated and measured; the original (error 0) is off a log axis.
  PlotSeries estimated{{}, {}, 0.12f, 0.35f, 0.75f, false, 2, "FLIP vs estimated cost"};
  PlotSeries measured{{}, {}, 0.9f, 0.45f, 0.1f, true, 2, "FLIP vs measured time"};
  // Measured times need not fall in the order of the estimates: each curve is drawn by x.
  std::vector<std::pair<double, double>> by_cost, by_time;
  for (const VariantPoint& p : r.path) {
    if (!(p.flip > 0)) continue;
    by_cost.emplace_back(p.cost_fraction, p.flip);
    by_time.emplace_back(base_seconds > 0 ? p.seconds / base_seconds : 1, p.flip);
  }
  for (auto* points : {&by_cost, &by_time}) std::sort(points->begin(), points->end());
  for (const auto& [x, y] : by_cost) estimated.x.push_back(x), estimated.y.push_back(y);
  for (const auto& [x, y] : by_time) measured.x.push_back(x), measured.y.push_back(y);
  const fs::path png = fs::path(path).replace_extension(".png");
  std::vector<PlotSeries> series{estimated, measured};
  // The compared shader is one point: a short thick stroke marks it.
  if (r.compared && r.compared->flip > 0) {
    const double x = r.compared->cost_fraction;
    series.push_back(PlotSeries{{x * 0.98, x * 1.02}, {r.compared->flip, r.compared->flip}, 0.85f, 0.1f, 0.1f, false, 7,
                                "versus, estimated cost"});
  }
  save_plot(png.string(), plot_series(series, {"error of each simplification against its cost", "cost, as a fraction of the original's",
                                                 "FLIP (log scale)"}));

  // Every point as a shader, so any of them can be rendered or trained on.
  const fs::path dir = fs::path(path).replace_extension("").string() + "_variants";
  fs::create_directories(dir);
  for (size_t s = 1; s < r.path.size(); ++s) {
    GlslEmitOptions emit;
    emit.header_comment = describe(shader, r, r.path[s]);
    char name[32];
    std::snprintf(name, sizeof name, "step_%02zu.glsl", s);
    write_file_atomic((dir / name).string(), emit_glsl(apply_edits(r.original, r.edits_of(r.path[s])), emit));
  }
}

}  // namespace

int shadec_simplify(int argc, char** argv) {
  CLI::App app{"Make a cheaper shader that renders close to the original (needs the shader's settings file)",
               "shadec simplify"};
  std::string shader, output, pareto, versus;
  SimplifyOptions o;
  app.add_option("shader", shader, "shader file (.glsl) with its settings (.json) beside it")->required();
  app.add_option("-o,--output", output, "the simplified shader (.glsl); its settings are written beside it")->required();
  CLI::Option* budget = app.add_option("--budget", o.budget, "estimated cost as a fraction of the original's")
      ->check(CLI::Range(0.001, 1.0))->capture_default_str();
  app.add_option("--versus", versus, "another simplification of the shader (a hand-made one) to score on the same "
                                     "frames; without --budget, its cost is the budget");
  app.add_option("--pareto", pareto, "also write every point of the search: TSV, PNG plot, and a folder of shaders");
  app.add_option("--width", o.width, "width of the frames the error is measured on")->check(CLI::Range(16, 4096))->capture_default_str();
  app.add_option("--views", o.error_views, "validation cameras the error is measured on")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_option("--fit-views", o.fit_views, "train cameras the fits sample")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_option("--spp", o.spp, "samples per pixel of the compared frames")->check(CLI::Range(1, 4096))->capture_default_str();
  app.add_option("--candidates", o.max_node_candidates, "values considered for replacement")->check(CLI::Range(0, 1000))->capture_default_str();
  app.add_option("--seed", o.seed, "camera draws and jitter")->capture_default_str();
  app.add_option("--threads", o.threads, "render threads (0: all cores)")->check(CLI::NonNegativeNumber);
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "no progress lines");
  if (const auto code = parse_command_line(app, argc, argv)) return *code;
  return run_command("shadec simplify", [&] {
    const fs::path out(output);
    if (out.extension() != ".glsl") throw UsageError("-o " + output + ": the output is a shader, name it .glsl");
    TraceChoice trace;
    trace.strategy = "full";
    const DenoiseScene scene = load_denoise_scene(shader, trace);
    const std::string settings_out = settings_path_for_shader(output);
    if (fs::exists(settings_out) && fs::equivalent(settings_out, scene.settings.json_path))
      throw UsageError("-o " + output + ": its settings file would be " + settings_out +
                       ", the original's; choose another name or folder");
    Program compared;
    if (!versus.empty()) {
      compared = load_shader(versus).program;
      o.compared = &compared;
      o.use_compared_cost = budget->count() == 0;
    }
    for (const std::string& path : {output, pareto})
      if (!path.empty() && fs::path(path).has_parent_path()) fs::create_directories(fs::path(path).parent_path());
    if (!quiet) o.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    const SimplifyResult r = simplify(scene, o);
    if (!pareto.empty()) write_pareto(pareto, shader, versus, r);
    const VariantPoint& chosen = r.path[r.chosen];
    if (!r.within_budget)
      throw std::runtime_error("no variant within budget " + fixed(r.budget, 3) + ": the cheapest found costs " +
                               fixed(chosen.cost_fraction, 3) + " of the original (nothing written" +
                               (pareto.empty() ? ")" : "; the search is in " + pareto + ")"));
    GlslEmitOptions emit;
    emit.header_comment = describe(shader, r, chosen);
    write_file_atomic(output, emit_glsl(apply_edits(r.original, r.edits_of(chosen)), emit));
    write_file_atomic(settings_out, settings_for(scene.settings, out));
    std::printf("%s: cost %s of the original (time %s), FLIP %s, %zu edits; settings in %s\n", output.c_str(),
                fixed(chosen.cost_fraction, 3).c_str(),
                fixed(r.path.front().seconds > 0 ? chosen.seconds / r.path.front().seconds : 1, 3).c_str(),
                general(chosen.flip).c_str(), chosen.edits.size(), settings_out.c_str());
    if (r.compared)
      std::printf("%s: cost %s of the original (time %s), FLIP %s\n", versus.c_str(), fixed(r.compared->cost_fraction, 3).c_str(),
                  fixed(r.path.front().seconds > 0 ? r.compared->seconds / r.path.front().seconds : 1, 3).c_str(),
                  general(r.compared->flip).c_str());
    return kExitDone;
  });
}

}  // namespace st
