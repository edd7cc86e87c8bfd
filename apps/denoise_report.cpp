// denoise_report: the results of a denoising experiment as Markdown (stdout) and one
// learning-curve PNG per shader (apps/lib/denoise_report.h).
//   denoise_report --runs experiments/denoise/runs/cpu --preset cpu --shaders "mandelbrot gear"
#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>

#include "apps/lib/denoise_report.h"

int main(int argc, char** argv) {
  CLI::App app{"Summarise a denoising experiment: tables of scores and learning curves."};
  std::string runs, preset, shaders;
  bool no_curves = false;
  app.add_option("--runs", runs, "the experiment's run directory: RUNS/<shader>/<features>-s<seed>/")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--preset", preset, "the preset's name, for the text")->required();
  app.add_option("--shaders", shaders, "shaders to list, in order (space-separated)")->required();
  app.add_flag("--no-curves", no_curves, "do not write RUNS/<shader>/curves.png");
  CLI11_PARSE(app, argc, argv);
  try {
    std::vector<std::pair<std::string, std::vector<st::ModelRun>>> table;
    std::istringstream names(shaders);
    for (std::string shader; names >> shader;) {
      const std::string dir = runs + "/" + shader;
      std::vector<st::ModelRun> shader_runs = st::read_shader_runs(dir);
      if (!no_curves && !shader_runs.empty()) st::save_learning_curves(shader_runs, dir + "/curves.png");
      table.emplace_back(shader, std::move(shader_runs));
    }
    std::cout << st::results_markdown(table, preset);
  } catch (const std::exception& e) {
    std::cerr << "denoise_report: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
