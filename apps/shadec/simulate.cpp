// shadec simulate FILE -o OUT.csv: runs a simulation program (compiler/LANGUAGE.md, e.g.
// shaders/boids.glsl) for some steps from the released random boids starts or from a CSV of
// states, and writes the states of every step (--every) as CSV; --png draws the agents'
// paths, --trace-exr writes the first step's trace as a multi-channel EXR (one pixel per
// agent and system, the trace manifest in its header).
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/lib/atomic_file.h"
#include "apps/lib/cli.h"
#include "apps/lib/image/plot.h"
#include "apps/lib/load_shader.h"
#include "apps/lib/output_paths.h"
#include "apps/lib/sim/boids_config.h"
#include "apps/lib/sim/boids_data.h"
#include "apps/shadec/commands.h"
#include "compiler/trace_manifest.h"
#include "runtime/exr_io.h"
#include "runtime/render.h"
#include "runtime/simulation.h"

namespace st {

namespace {

// Rows "system,agent,s0,s1,s2,s3" (a header line is skipped); every (system, agent) once.
std::vector<float> read_states(const std::string& path, int agents, int* systems) {
  std::istringstream in(read_file(path));
  std::string line;
  std::vector<std::vector<float>> rows;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line.find_first_not_of("0123456789-+., eE\r") != std::string::npos) {
      if (line_number == 1) continue;  // header
      throw std::runtime_error(path + ":" + std::to_string(line_number) + ": expected system,agent,s0,s1,s2,s3");
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream row(line);
    long system, agent;
    float s[4];
    if (!(row >> system >> agent >> s[0] >> s[1] >> s[2] >> s[3]) || system < 0 || agent < 0 || agent >= agents ||
        !std::isfinite(s[0]) || !std::isfinite(s[1]) || !std::isfinite(s[2]) || !std::isfinite(s[3]))
      throw std::runtime_error(path + ":" + std::to_string(line_number) + ": expected system,agent,s0,s1,s2,s3 with 0 <= agent < " +
                               std::to_string(agents) + " and finite states");
    if (size_t(system) >= rows.size()) rows.resize(size_t(system) + 1);
    auto& r = rows[size_t(system)];
    if (r.empty()) r.assign(size_t(agents) * 4, NAN);
    if (!std::isnan(r[size_t(agent) * 4])) throw std::runtime_error(path + ":" + std::to_string(line_number) + ": agent listed twice");
    for (int j = 0; j < 4; ++j) r[size_t(agent) * 4 + size_t(j)] = s[j];
  }
  std::vector<float> states;
  for (size_t s = 0; s < rows.size(); ++s) {
    for (float v : rows[s])
      if (std::isnan(v)) throw std::runtime_error(path + ": system " + std::to_string(s) + " lacks some agents");
    if (rows[s].empty()) throw std::runtime_error(path + ": system " + std::to_string(s) + " has no agents");
    states.insert(states.end(), rows[s].begin(), rows[s].end());
  }
  if (states.empty()) throw std::runtime_error(path + ": no states");
  *systems = int(rows.size());
  return states;
}

void append_rows(std::ostringstream& csv, int step, const std::vector<float>& states, int agents) {
  for (size_t i = 0; i < states.size() / 4; ++i)
    csv << step << ',' << i / size_t(agents) << ',' << i % size_t(agents) << ',' << states[i * 4] << ','
        << states[i * 4 + 1] << ',' << states[i * 4 + 2] << ',' << states[i * 4 + 3] << '\n';
}

}  // namespace

int shadec_simulate(int argc, char** argv) {
  CLI::App app{"Run a simulation program (compiler/LANGUAGE.md) and write its states", "shadec simulate"};
  std::string file, output, init, png, trace_exr;
  int agents = 40, systems = 1, steps = 600, every = 1, m = 1, threads = 0;
  long seed = 1;
  app.add_option("file", file, "simulation program (.glsl), e.g. shaders/boids.glsl")->required()->check(CLI::ExistingFile);
  app.add_option("-o,--output", output, "states of every --every-th step as CSV: step,system,agent,s0,s1,s2,s3")->required();
  app.add_option("--agents", agents, "agents per system")->check(CLI::Range(1, 1 << 16))->capture_default_str();
  app.add_option("--systems", systems, "independent systems (random starts)")->check(CLI::Range(1, 1 << 16))->capture_default_str();
  app.add_option("--init", init, "start from these states (CSV system,agent,s0,s1,s2,s3) instead of random boids starts")
      ->check(CLI::ExistingFile);
  app.add_option("--seed", seed, "seed of the random starts")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--steps", steps, "steps to run")->check(CLI::Range(1, 10000000))->capture_default_str();
  app.add_option("--m", m, "step multiplier: each step is m/120 s (1: the boids' fine step)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--every", every, "write every N-th step")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--png", png, "the agents' paths (positions s0, s1 in the boids' world box)");
  app.add_option("--trace-exr", trace_exr, "the first step's full trace as EXR (agents x systems pixels)");
  app.add_option("--threads", threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
  if (const auto code = parse_command_line(app, argc, argv)) return *code;
  return run_command("shadec simulate", [&] {
    check_output_files({{"-o", output, ".csv"}, {"--png", png, ".png"}, {"--trace-exr", trace_exr, ".exr"}}, {file});
    TracePipelineOptions trace;
    trace.strategy = "full";
    const LoadedShader shader = load_shader(file, trace);
    const Simulator simulator(shader.program, agents, threads);
    std::vector<float> states;
    if (!init.empty()) {
      states = read_states(init, agents, &systems);
    } else {
      std::mt19937_64 rng(static_cast<uint64_t>(seed));
      for (int s = 0; s < systems; ++s) {
        const std::vector<float> flock = random_flock(agents, rng);
        states.insert(states.end(), flock.begin(), flock.end());
      }
    }
    const std::vector<float> dt(size_t(systems), boids_step_length(m));
    std::ostringstream csv;
    csv << "step,system,agent,s0,s1,s2,s3\n" << std::setprecision(9);
    append_rows(csv, 0, states, agents);
    std::vector<PlotPath> paths(size_t(systems) * agents);
    auto add_positions = [&] {
      for (size_t i = 0; i < paths.size(); ++i) paths[i].x.push_back(states[i * 4]), paths[i].y.push_back(states[i * 4 + 1]);
    };
    add_positions();
    std::vector<float> next, trace_planes;
    Frame first_step;  // written with the other outputs at the end: all of them or none
    for (int step = 1; step <= steps; ++step) {
      const bool traced = step == 1 && !trace_exr.empty();
      simulator.step(states, dt, next, traced ? &trace_planes : nullptr);
      if (traced) {
        first_step.width = agents, first_step.height = systems;
        const size_t lanes = size_t(agents) * systems;
        first_step.color.resize(3 * lanes);
        first_step.aux_names = {"next_state.s0", "next_state.s1", "next_state.s2", "next_state.s3"};
        first_step.aux.resize(4 * lanes);
        for (size_t lane = 0; lane < lanes; ++lane)
          for (size_t j = 0; j < 4; ++j) {
            first_step.aux[j * lanes + lane] = next[lane * 4 + j];
            if (j < 3) first_step.color[j * lanes + lane] = next[lane * 4 + j];
          }
        first_step.trace = std::move(trace_planes);
      }
      states.swap(next);
      if (step % every == 0) append_rows(csv, step, states, agents);
      add_positions();
    }
    if (!trace_exr.empty()) write_exr(trace_exr, first_step, trace_manifest(shader.program), false, {}, ExrCompression::Piz);
    write_file_atomic(output, csv.str());
    if (!png.empty()) {
      for (size_t i = 0; i < paths.size(); ++i) {
        paths[i].r = 0.12f, paths[i].g = 0.35f + 0.3f * float(i % 3) / 2, paths[i].b = 0.8f;
        if (i == 0) paths[i].label = file + ": " + std::to_string(steps) + " steps of " + std::to_string(m) + "/120 s";
      }
      save_plot(png, plot_paths(paths, -96, 96, -64, 64));
    }
    std::printf("%s: %d system(s) of %d agents, %d steps of %d/120 s -> %s\n", file.c_str(), systems, agents, steps, m,
                output.c_str());
    return 0;
  });
}

}  // namespace st
