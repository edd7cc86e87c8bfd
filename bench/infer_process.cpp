// bench_infer_process: what one `infer` run costs a user, a new process each time, with the
// input rendered band by band of rows (the default) and as a whole (--whole-input), in
// alternating rounds. Prints per mode the medians of the process's wall time and of the
// render, whitening and network times `infer` reports, and the ratio bands/whole of the
// whole process (median of per-round ratios; neighbouring VMs make this host's speed drift).
//
// Run from the repository root:
//   build/bench/bench_infer_process [--rounds 5] [--model models/mandelbrot/trace] [--precision auto]
//                                   [--threads 2]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct Run {
  double process = 0, render = 0, whiten = 0, network = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"whole-process cost of infer, band by band against the whole input"};
  int rounds = 5, threads = 2;
  std::string model = "models/mandelbrot/trace", precision = "auto";
  app.add_option("--rounds", rounds, "rounds of one run of each mode")->check(CLI::Range(1, 100));
  app.add_option("--model", model, "model directory")->check(CLI::ExistingDirectory);
  app.add_option("--precision", precision, "infer --precision")->check(CLI::IsMember({"auto", "fp32", "bf16"}));
  app.add_option("--threads", threads, "infer --threads")->check(CLI::Range(1, 1024));
  CLI11_PARSE(app, argc, argv);
  const std::string infer = std::string(SHADETRACE_BINARY_DIR) + "/apps/infer";
  const std::string json = "/tmp/bench_infer_process.json", exr = "/tmp/bench_infer_process.exr";
  auto run = [&](bool whole) {
    const std::string cmd = infer + " --model " + model + " --test-set similar --index 1 -o " + exr +
                            " --metrics-json " + json + " --precision " + precision + " --threads " +
                            std::to_string(threads) + (whole ? " --whole-input" : "") + " > /dev/null 2>&1";
    const auto t0 = std::chrono::steady_clock::now();
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "bench_infer_process: failed: %s\n", cmd.c_str());
      std::exit(1);
    }
    Run r;
    r.process = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in);
    r.render = j.at("render_seconds");
    r.whiten = j.at("whiten_seconds");
    r.network = j.at("network_seconds");
    return r;
  };
  std::vector<Run> runs[2];
  std::vector<double> ratios;
  run(false);  // warm-up: the binary and the model files in the page cache
  for (int k = 0; k < rounds; ++k) {
    runs[0].push_back(run(false));
    runs[1].push_back(run(true));
    ratios.push_back(runs[0].back().process / runs[1].back().process);
  }
  std::printf("infer of %s, similar 1, --precision %s, %d threads, medians of %d rounds (s)\n", model.c_str(),
              precision.c_str(), threads, rounds);
  std::printf("%-12s %9s %9s %9s %9s\n", "input", "process", "render", "whiten", "network");
  for (int m = 0; m < 2; ++m) {
    auto col = [&](double Run::*f) {
      std::vector<double> v;
      for (const Run& r : runs[m]) v.push_back(r.*f);
      return median(v);
    };
    std::printf("%-12s %9.3f %9.3f %9.3f %9.3f\n", m ? "whole" : "bands", col(&Run::process), col(&Run::render),
                col(&Run::whiten), col(&Run::network));
  }
  std::printf("whole process, bands / whole: %.2fx (median of per-round ratios)\n", median(ratios));
  return 0;
}
