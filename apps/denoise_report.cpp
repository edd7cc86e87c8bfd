// denoise_report: the results of a denoising experiment as Markdown (stdout) and one
// learning-curve PNG per shader (apps/lib/learn/denoise_report.h).
//   denoise_report --runs experiments/denoise/runs/cpu --preset cpu --shaders "mandelbrot gear"
//   denoise_report --ablation-base runs/quick-base/mandelbrot --ablation "uniform trace=runs/quick-uniform/mandelbrot"
//   denoise_report --trace-study --runs experiments/denoise/runs --preset quick --shaders "mandelbrot trippy_heart"
//   denoise_report --sequences "ours=DIR rgbx=DIR2" --ratio ours/rgbx
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "apps/lib/cli.h"
#include "apps/lib/learn/denoise_report.h"
#include "apps/lib/learn/sequence_report.h"
#include "apps/lib/learn/trace_study.h"

int main(int argc, char** argv) {
  CLI::App app{"Summarise a denoising experiment: tables of scores and learning curves."};
  std::string runs, preset, shaders, ablation_base;
  std::vector<std::string> ablations;
  bool no_curves = false, include_unfinished = false;
  app.add_option("--runs", runs, "the experiment's run directory: RUNS/<shader>/<features>-s<seed>/")
      ->check(CLI::ExistingDirectory);
  app.add_option("--preset", preset, "the preset's name, for the text");
  app.add_option("--shaders", shaders, "shaders to list, in order (space-separated)");
  app.add_flag("--no-curves", no_curves, "do not write RUNS/<shader>/curves.png");
  app.add_flag("--include-unfinished", include_unfinished,
               "also tabulate models scored before their last epoch (marked with the epochs run)");
  app.add_option("--ablation-base", ablation_base, "instead of the results: an ablation table against this "
                 "RUNS/<shader> directory (every item on)")->check(CLI::ExistingDirectory);
  app.add_option("--ablation", ablations, "ITEM=RUNS/<shader>: a variant with ITEM turned off (repeatable)");
  bool trace_study = false;
  std::string divisors = "2 4 8 16", figures;
  app.add_flag("--trace-study", trace_study,
               "instead of the results: the trace-subsampling study (paper 6.2, Appendix J) of the variants "
               "RUNS/<preset>-ts-full/<shader> and RUNS/<preset>-ts-<oracle|uniform|opponent>-<k>/<shader> "
               "(experiments/trace_analysis/run.sh)");
  app.add_option("--divisors", divisors, "with --trace-study: the k of N = T/k (space-separated)");
  app.add_option("--figures", figures, "with --trace-study: write the Figure 8 plot of each shader as DIR/<shader>.png");
  std::vector<std::string> sequences, ratios;
  app.add_option("--sequences", sequences,
                 "instead of the results: the temporal test (Appendix F, Table 2) of models given as LABEL=DIR, "
                 "DIR holding one infer --frames --metrics-json file per test sequence (experiments/temporal/run.sh)");
  app.add_option("--ratio", ratios, "with --sequences: A/B prints model A's figures over model B's (repeatable)");
  if (const auto code = st::parse_command_line(app, argc, argv)) return *code;
  return st::run_command("denoise_report", [&] {
    if (!sequences.empty()) {
      std::vector<st::SequenceSummary> models;
      for (const std::string& s : sequences) {
        const size_t eq = s.find('=');
        if (eq == std::string::npos || eq == 0) throw st::UsageError("--sequences '" + s + "': expected LABEL=DIR");
        if (!std::filesystem::is_directory(s.substr(eq + 1)))
          throw st::UsageError("--sequences '" + s + "': no directory '" + s.substr(eq + 1) + "'");
        models.push_back(st::summarise_sequences({s.substr(0, eq), s.substr(eq + 1)}));
      }
      std::cout << st::sequence_markdown(models, ratios);
      return 0;
    }
    if (!ablation_base.empty()) {
      std::vector<st::AblationVariant> variants;
      for (const std::string& a : ablations) {
        // The item is prose and may hold '=' ("k = 2"); the directory is what follows the last.
        const size_t eq = a.rfind('=');
        if (eq == std::string::npos || eq == 0) throw st::UsageError("--ablation '" + a + "': expected ITEM=DIR");
        const std::string dir = a.substr(eq + 1);
        if (!std::filesystem::is_directory(dir))
          throw st::UsageError("--ablation '" + a + "': no directory '" + dir + "'");
        variants.push_back({a.substr(0, eq), dir});
      }
      std::cout << st::ablation_markdown(ablation_base, variants);
      return 0;
    }
    if (trace_study) {
      if (runs.empty() || preset.empty() || shaders.empty())
        throw st::UsageError("--trace-study needs --runs, --preset and --shaders");
      std::vector<st::TraceStudy> studies;
      std::istringstream names(shaders);
      for (std::string shader; names >> shader;) {
        st::TraceStudy study{shader, runs + "/" + preset + "-ts-full/" + shader, {}};
        std::istringstream ks(divisors);
        for (int k; ks >> k;)
          for (const char* strategy : {"oracle", "uniform", "opponent"})
            study.runs.push_back({strategy, k, runs + "/" + preset + "-ts-" + strategy + "-" + std::to_string(k) + "/" + shader});
        studies.push_back(std::move(study));
      }
      std::cout << st::trace_study_markdown(studies, figures);
      return 0;
    }
    if (runs.empty() || preset.empty() || shaders.empty())
      throw st::UsageError("--runs, --preset and --shaders are required (or --ablation-base)");
    std::vector<std::pair<std::string, std::vector<st::ModelRun>>> table;
    std::istringstream names(shaders);
    for (std::string shader; names >> shader;) {
      const std::string dir = runs + "/" + shader;
      std::vector<st::ModelRun> shader_runs = st::read_shader_runs(dir);
      if (!no_curves && !shader_runs.empty()) st::save_learning_curves(shader_runs, dir + "/curves.png");
      table.emplace_back(shader, std::move(shader_runs));
    }
    // A shared run (run.sh --shared) keeps the shared layers beside the shaders' encoders.
    const bool shared = std::filesystem::is_directory(runs + "/_shared");
    std::cout << st::results_markdown(table, preset, include_unfinished, shared);
    return 0;
  });
}
