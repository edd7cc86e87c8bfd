// Peak memory of a multi-sample reference render against a 1-spp render (issue 3 target:
// the 1000-spp reference at most 2x the 1-spp render), each measured as the resident-set
// high-water mark (getrusage ru_maxrss) of a fresh child process running only that render.
//
// usage: bench_render_memory [--shader FILE] [--width W] [--height H] [--spp S] [--threads T]
// (defaults: tests/runtime/data/gradient.glsl, 960x640, 1000 spp, all cores)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "apps/lib/load_shader.h"
#include "runtime/render.h"

namespace {

struct Config {
  std::string shader = "tests/runtime/data/gradient.glsl";  // run from the repository root
  int width = 960, height = 640, spp = 1000, threads = 0;
};

// The child: compile, render once, report seconds on stdout. Its ru_maxrss is the figure.
int child_render(const Config& c, int spp, bool trace) {
  st::Program program;
  try {
    program = st::load_shader(c.shader).program;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  st::Renderer renderer(program, st::SceneSettings{});
  st::RenderRequest r;
  r.image_width = r.width = c.width;
  r.image_height = r.height = c.height;
  r.spp = spp;
  r.trace = trace;
  r.jitter_channels = spp == 1;
  r.sigma = spp == 1 ? 0.3f : 0.5f;
  r.threads = c.threads;
  const auto t0 = std::chrono::steady_clock::now();
  const st::Frame f = renderer.render(r);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%.3f %zu\n", s, f.trace.size() / (size_t(c.width) * c.height));
  return 0;
}

struct Measurement {
  bool ok = false;
  double seconds = 0, max_rss_mib = 0;
  size_t trace_planes = 0;
};

Measurement measure(const Config& c, int spp, bool trace) {
  int pipe_fd[2];
  if (pipe(pipe_fd) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    // exec a fresh image so nothing of the parent's heap counts against the child.
    dup2(pipe_fd[1], STDOUT_FILENO);
    close(pipe_fd[0]);
    const std::string w = std::to_string(c.width), h = std::to_string(c.height), s = std::to_string(spp),
                      t = std::to_string(c.threads);
    execl("/proc/self/exe", "bench_render_memory", "--child", c.shader.c_str(), w.c_str(), h.c_str(), s.c_str(),
          t.c_str(), trace ? "1" : "0", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(pipe_fd[1]);
  char buf[128] = {};
  const ssize_t got = read(pipe_fd[0], buf, sizeof buf - 1);
  close(pipe_fd[0]);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  Measurement m;
  m.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && got > 0 &&
         std::sscanf(buf, "%lf %zu", &m.seconds, &m.trace_planes) == 2;
  m.max_rss_mib = double(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 8 && !std::strcmp(argv[1], "--child")) {
    Config c;
    c.shader = argv[2];
    c.width = std::atoi(argv[3]);
    c.height = std::atoi(argv[4]);
    c.threads = std::atoi(argv[6]);
    return child_render(c, std::atoi(argv[5]), argv[7][0] == '1');
  }
  Config c;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--shader") c.shader = argv[i + 1];
    else if (flag == "--width") c.width = std::atoi(argv[i + 1]);
    else if (flag == "--height") c.height = std::atoi(argv[i + 1]);
    else if (flag == "--spp") c.spp = std::atoi(argv[i + 1]);
    else if (flag == "--threads") c.threads = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "bench_render_memory: unknown flag %s\n", argv[i]);
      return 2;
    }
  }
  std::printf("render memory: %s at %dx%d, threads %d (0 = all)\n", c.shader.c_str(), c.width, c.height, c.threads);
  std::printf("%-28s %10s %12s %8s\n", "render", "seconds", "peak RSS MiB", "vs 1spp");
  const Measurement one = measure(c, 1, false);
  const Measurement traced = measure(c, 1, true);
  const Measurement many = measure(c, c.spp, false);
  if (!one.ok || !traced.ok || !many.ok) {
    std::fprintf(stderr, "bench_render_memory: a child render failed\n");
    return 1;
  }
  auto row = [&](const std::string& name, const Measurement& m) {
    std::printf("%-28s %10.2f %12.1f %7.2fx\n", name.c_str(), m.seconds, m.max_rss_mib, m.max_rss_mib / one.max_rss_mib);
  };
  row("1 spp, no trace", one);
  row("1 spp, trace (" + std::to_string(traced.trace_planes) + " planes)", traced);
  row(std::to_string(c.spp) + " spp reference", many);
  const double ratio = many.max_rss_mib / one.max_rss_mib;
  std::printf("%d-spp reference peak memory = %.2fx the 1-spp render (target <= 2x): %s\n", c.spp, ratio,
              ratio <= 2.0 ? "met" : "NOT met");
  return 0;
}
