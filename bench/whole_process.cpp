// bench_whole_process: what a user times. Per conformance shader at 960x640, 1 spp, the wall
// time of whole processes, start-up and file writing included:
//   mesa    mesa_render SHADER --out F.raw (Mesa llvmpipe: compile, GL context, render, write
//           960x640 float32 RGBA), LP_NUM_THREADS = --threads
//   render  shadec render SHADER --no-trace -o F.exr (its default codec for that file)
//   zip     the same with --compression zip (the codec it used before, OpenEXR's usual one)
//   check   shadec check SHADER
// and, with --trace, shadec render with the default 200-channel trace under the default codec
// (PIZ) and under ZIP, with the files' sizes. Issue 18's targets: render <= 1.0x mesa
// (median over the shaders), check <= 50 ms.
//
// This host's speed drifts over seconds (neighbouring VMs share it), so every shader is
// measured in --rounds rounds of one run of each command in turn; times are medians over the
// rounds, ratios the medians of the per-round ratios.
// Run from the repository root:  build/bench/bench_whole_process [--rounds 7] [--threads 2] [--trace]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include "tests/tools/conformance_suite.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Runs argv with the environment plus `extra_env`, output to /dev/null; milliseconds of
// wall time, or a negative value when it fails.
double run_ms(const std::vector<std::string>& argv, const std::vector<std::string>& extra_env) {
  std::vector<char*> args, env;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  for (char** e = environ; *e; ++e) env.push_back(*e);
  for (const std::string& e : extra_env) env.push_back(const_cast<char*>(e.c_str()));
  env.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid;
  const int spawned = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), env.data());
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  int status = 0;
  waitpid(pid, &status, 0);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? ms : -1;
}

struct Command {
  std::string name;
  std::vector<std::string> argv, env;
  std::string output;  // file whose size is reported, if any
};

}  // namespace

int main(int argc, char** argv) {
  int rounds = 7, threads = 2;
  bool with_trace = false;
  CLI::App app{"Whole-process times of shadec render and check against Mesa's llvmpipe"};
  app.add_option("--rounds", rounds, "rounds of one run of each command")->check(CLI::Range(1, 1000));
  app.add_option("--threads", threads, "render threads of both (shadec --threads, LP_NUM_THREADS)")
      ->check(CLI::Range(1, 256));
  app.add_flag("--trace", with_trace, "also render with the 200-channel trace, PIZ against ZIP");
  CLI11_PARSE(app, argc, argv);

  std::error_code ec;
  const fs::path build = fs::read_symlink("/proc/self/exe", ec).parent_path().parent_path();
  const std::string shadec = (build / "apps" / "shadec").string(), mesa = (build / "tests/tools/mesa_render").string();
  for (const std::string& tool : {shadec, mesa})
    if (!fs::exists(tool)) {
      std::fprintf(stderr, "bench_whole_process: %s is not built\n", tool.c_str());
      return 1;
    }
  std::vector<std::string> shaders;
  for (const auto& entry : fs::directory_iterator("shaders/conformance"))
    if (entry.path().extension() == ".glsl") shaders.push_back(entry.path().string());
  std::sort(shaders.begin(), shaders.end());
  if (shaders.empty()) {
    std::fprintf(stderr, "bench_whole_process: no shaders/conformance/*.glsl (run from the repository root)\n");
    return 1;
  }
  const fs::path scratch = fs::temp_directory_path() / ("bench_whole_process." + std::to_string(getpid()));
  fs::create_directories(scratch);
  const std::string t = std::to_string(threads), raw = (scratch / "mesa.raw").string(),
                    exr = (scratch / "frame.exr").string();

  std::printf("bench_whole_process: 960x640, 1 spp, %d threads, %d rounds; wall ms of whole processes (medians)\n",
              threads, rounds);
  std::printf("%-24s %8s %8s %7s %8s %7s %7s", "shader", "mesa", "render", "ratio", "zip", "ratio", "check");
  if (with_trace) std::printf(" %9s %9s %7s %7s", "trace:piz", "trace:zip", "MB piz", "MB zip");
  std::printf("\n");
  std::vector<double> render_ratios, zip_ratios, checks;
  for (const std::string& shader : shaders) {
    const std::string name = fs::path(shader).stem().string();
    const std::vector<std::string> common = {"--width", "960", "--height", "640", "--time", "1.7"};
    // The textures the shader's header names, bound alike in both.
    std::vector<std::string> shadec_textures, mesa_textures;
    const std::array<std::string, 4> textures = st::tools::declared_textures(shader);
    for (size_t n = 0; n < textures.size(); ++n)
      if (!textures[n].empty()) {
        shadec_textures.insert(shadec_textures.end(), {"--texture", "iChannel" + std::to_string(n) + "=" + textures[n]});
        mesa_textures.insert(mesa_textures.end(), {"--texture", std::to_string(n) + "=" + textures[n]});
      }
    auto shadec_render = [&](std::vector<std::string> extra) {
      std::vector<std::string> a = {shadec, "render", shader, "-o", exr, "--no-settings", "--threads", t};
      a.insert(a.end(), common.begin(), common.end());
      a.insert(a.end(), shadec_textures.begin(), shadec_textures.end());
      a.insert(a.end(), extra.begin(), extra.end());
      return a;
    };
    std::vector<Command> commands = {
        {"mesa", {mesa, shader, "--out", raw}, {"LP_NUM_THREADS=" + t}, ""},
        {"render", shadec_render({"--no-trace"}), {}, ""},
        {"zip", shadec_render({"--no-trace", "--compression", "zip"}), {}, ""},
        {"check", {shadec, "check", shader}, {}, ""},
    };
    commands[0].argv.insert(commands[0].argv.end(), common.begin(), common.end());
    commands[0].argv.insert(commands[0].argv.end(), mesa_textures.begin(), mesa_textures.end());
    if (with_trace) {
      commands.push_back({"trace:piz", shadec_render({}), {}, exr});
      commands.push_back({"trace:zip", shadec_render({"--compression", "zip"}), {}, exr});
    }
    std::map<std::string, std::vector<double>> ms;
    std::map<std::string, double> megabytes;
    std::vector<double> render_ratio, zip_ratio;
    bool failed = false;
    for (int r = 0; r < rounds && !failed; ++r) {
      std::map<std::string, double> round;
      for (const Command& c : commands) {
        const double m = run_ms(c.argv, c.env);
        if (m < 0) {
          std::fprintf(stderr, "bench_whole_process: %s failed on %s\n", c.name.c_str(), shader.c_str());
          failed = true;
          break;
        }
        round[c.name] = m;
        ms[c.name].push_back(m);
        if (!c.output.empty()) megabytes[c.name] = double(fs::file_size(c.output)) / 1e6;
      }
      if (failed) break;
      render_ratio.push_back(round["render"] / round["mesa"]);
      zip_ratio.push_back(round["zip"] / round["mesa"]);
    }
    if (failed) continue;
    render_ratios.push_back(median(render_ratio));
    zip_ratios.push_back(median(zip_ratio));
    checks.push_back(median(ms["check"]));
    std::printf("%-24s %8.0f %8.0f %6.2fx %8.0f %6.2fx %7.1f", name.c_str(), median(ms["mesa"]),
                median(ms["render"]), median(render_ratio), median(ms["zip"]), median(zip_ratio),
                median(ms["check"]));
    if (with_trace)
      std::printf(" %9.0f %9.0f %7.1f %7.1f", median(ms["trace:piz"]), median(ms["trace:zip"]), megabytes["trace:piz"],
                  megabytes["trace:zip"]);
    std::printf("\n");
    std::fflush(stdout);
  }
  fs::remove_all(scratch, ec);
  if (render_ratios.empty()) return 1;
  std::printf("%-24s %8s %8s %6.2fx %8s %6.2fx %7.1f   (target: render <= 1.00x, check <= 50 ms)\n", "median", "",
              "", median(render_ratios), "", median(zip_ratios), median(checks));
  return 0;
}
