// mesa_render: renders a shadetrace-dialect shader with Mesa (OSMesa, GL 3.3 core context,
// a GLSL ES 3.00 fragment shader) into a float32 RGBA framebuffer. The oracle for the
// conformance tests and the llvmpipe side of bench_render_vs_llvmpipe.
//
// The Gallium driver is chosen by Mesa from the environment: GALLIUM_DRIVER=llvmpipe
// (default) or softpipe; LP_NUM_THREADS sets llvmpipe's thread count.
//
// Output (--out): W*H*4 little-endian float32, RGBA interleaved, rows from y = 0 (the
// bottom row, fragCoord.y = 0.5, as in Shadertoy) upwards. Exit status: 0 success, 1 error
// (compile errors print the GL info log as file:line:col), 3 no GL context from Mesa. --png writes an 8-bit preview
// (top row first, values clamped to [0, 1], no further transfer curve: Shadertoy colours
// are display values).
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/glcorearb.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <png.h>

#include "tests/tools/shadertoy_wrap.h"

namespace {

struct Options {
  std::string shader;
  int width = 960, height = 640;
  int image_width = 0, image_height = 0;  // iResolution; 0 = the framebuffer size
  float x0 = 0, y0 = 0;                   // fragCoord of the bottom-left sample minus 0.5
  float stride_x = 1, stride_y = 1;       // pixel step between samples
  float time = 0, time_delta = 1.0f / 60.0f;
  int frame = 0;
  std::vector<float> mouse{0, 0, 0, 0};
  std::string out, png;
  std::vector<std::string> textures;  // "N=FILE": iChannelN
  int repeat = 0;
  bool verbose = false;
};

// Exit status 3 means "Mesa cannot give us a context here" (callers may skip), 1 any other
// failure (unreadable shader, compile error, unwritable output).
constexpr int kExitNoContext = 3;

[[noreturn]] void fail(const std::string& message, int status = 1) {
  std::fprintf(stderr, "mesa_render: error: %s\n", message.c_str());
  std::exit(status);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot read shader '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Mesa's log lines look like "0:12(5): error: ..."; make them "file:12:5: error: ...".
std::string rewrite_info_log(const std::string& log, const std::string& file) {
  std::istringstream in(log);
  std::string line, out;
  while (std::getline(in, line)) {
    int src = 0, ln = 0, col = 0, used = 0;
    if (std::sscanf(line.c_str(), "%d:%d(%d):%n", &src, &ln, &col, &used) == 3 && used > 0)
      out += file + ":" + std::to_string(ln) + ":" + std::to_string(col) + ":" + line.substr(used);
    else
      out += line;
    out += '\n';
  }
  return out;
}

GLuint compile_shader(GLenum kind, const std::string& source, const std::string& file) {
  GLuint shader = glCreateShader(kind);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(static_cast<size_t>(std::max(length, 1)), '\0');
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    log.resize(std::strlen(log.c_str()));
    std::fprintf(stderr, "%s", rewrite_info_log(log, file).c_str());
    fail("GLSL compilation of '" + file + "' failed");
  }
  return shader;
}

GLuint link_program(const std::string& fragment_source, const std::string& file) {
  // A triangle covering the viewport, from gl_VertexID alone (no vertex buffers).
  const std::string vertex_source =
      "#version 300 es\n"
      "void main() {\n"
      "  vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));\n"
      "  gl_Position = vec4(p, 0.0, 1.0);\n"
      "}\n";
  GLuint vs = compile_shader(GL_VERTEX_SHADER, vertex_source, "<mesa_render vertex shader>");
  GLuint fs = compile_shader(GL_FRAGMENT_SHADER, fragment_source, file);
  GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096] = {};
    glGetProgramInfoLog(program, sizeof log, nullptr, log);
    std::fprintf(stderr, "%s\n", log);
    fail("GLSL link of '" + file + "' failed");
  }
  return program;
}

void set_uniforms(GLuint program, const Options& o) {
  glUseProgram(program);
  auto loc = [&](const char* name) { return glGetUniformLocation(program, name); };
  float rw = static_cast<float>(o.image_width ? o.image_width : o.width);
  float rh = static_cast<float>(o.image_height ? o.image_height : o.height);
  glUniform3f(loc("iResolution"), rw, rh, 1.0f);
  glUniform1f(loc("iTime"), o.time);
  glUniform1f(loc("iTimeDelta"), o.time_delta);
  glUniform1i(loc("iFrame"), o.frame);
  glUniform4f(loc("iMouse"), o.mouse[0], o.mouse[1], o.mouse[2], o.mouse[3]);
  glUniform2f(loc("st_origin"), o.x0, o.y0);
  glUniform2f(loc("st_stride"), o.stride_x, o.stride_y);
}

// Binds each "N=FILE" (an 8-bit PNG) as iChannelN the way runtime/texture.h samples it:
// values normalised to [0, 1] and stored as floats (so that filtering is done in float, as
// ours is), the file's bottom row at v = 0, grey as RGB, missing alpha 1, bilinear with
// repeat wrap and no mip levels (texture() and textureLod(..., 0.0) read level 0), and
// iChannelResolution[N] set to its size. Texture unit N + 1 (unit 0 holds the framebuffer's).
void bind_textures(GLuint program, const std::vector<std::string>& bindings) {
  for (const std::string& binding : bindings) {
    const size_t eq = binding.find('=');
    if (eq != 1 || binding[0] < '0' || binding[0] > '3')
      fail("--texture '" + binding + "': expected N=FILE with N in 0-3");
    const int channel = binding[0] - '0';
    const std::string path = binding.substr(2);
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, path.c_str())) fail("cannot read texture '" + path + "': " + image.message);
    image.format = PNG_FORMAT_RGBA;
    const int w = static_cast<int>(image.width), h = static_cast<int>(image.height);
    std::vector<unsigned char> bytes(PNG_IMAGE_SIZE(image));
    if (!png_image_finish_read(&image, nullptr, bytes.data(), 0, nullptr))
      fail("cannot read texture '" + path + "': " + image.message);
    std::vector<float> texels(bytes.size());
    for (int y = 0; y < h; ++y)  // GL's first row is v = 0: the file's bottom row
      for (size_t i = 0; i < static_cast<size_t>(w) * 4; ++i)
        texels[static_cast<size_t>(y) * w * 4 + i] = bytes[static_cast<size_t>(h - 1 - y) * w * 4 + i] / 255.0f;
    GLuint texture = 0;
    glGenTextures(1, &texture);
    glActiveTexture(GL_TEXTURE1 + channel);
    glBindTexture(GL_TEXTURE_2D, texture);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, texels.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    const std::string sampler = "iChannel" + std::to_string(channel);
    const std::string resolution = "iChannelResolution[" + std::to_string(channel) + "]";
    glUniform1i(glGetUniformLocation(program, sampler.c_str()), 1 + channel);
    glUniform3f(glGetUniformLocation(program, resolution.c_str()), static_cast<float>(w), static_cast<float>(h), 1.0f);
  }
  glActiveTexture(GL_TEXTURE0);
}

void draw_and_finish() {
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glFinish();
}

// Writes to a temporary name, then renames: no half-written output on failure.
void write_atomically(const std::string& path, const void* data, size_t bytes) {
  std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail("cannot write '" + path + "'");
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
    if (!out) {
      out.close();
      std::filesystem::remove(tmp);
      fail("cannot write '" + path + "'");
    }
  }
  std::filesystem::rename(tmp, path);
}

void write_png(const std::string& path, const std::vector<float>& rgba, int w, int h) {
  std::vector<unsigned char> pixels(static_cast<size_t>(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) {
        float v = rgba[(static_cast<size_t>(h - 1 - y) * w + x) * 4 + c];
        v = c == 3 ? 1.0f : std::clamp(v, 0.0f, 1.0f);  // NaN clamps to 0 below
        pixels[(static_cast<size_t>(y) * w + x) * 4 + c] =
            static_cast<unsigned char>(v == v ? v * 255.0f + 0.5f : 0.0f);
      }
  std::string tmp = path + ".tmp.png";
  // libpng's simplified API: OpenImageIO would add its start-up time to this process's,
  // which bench_whole_process measures as Mesa's.
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(w);
  image.height = static_cast<png_uint_32>(h);
  image.format = PNG_FORMAT_RGBA;
  if (!png_image_write_to_file(&image, tmp.c_str(), 0, pixels.data(), 0, nullptr)) {
    std::filesystem::remove(tmp);
    fail("cannot write PNG '" + path + "': " + image.message);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Render a shadetrace-dialect shader with Mesa (OSMesa) into float32 RGBA"};
  app.add_option("shader", o.shader, "shader file (.glsl)")->required();
  app.add_option("--width", o.width, "framebuffer width")->check(CLI::Range(1, 16384));
  app.add_option("--height", o.height, "framebuffer height")->check(CLI::Range(1, 16384));
  app.add_option("--image-width", o.image_width, "iResolution.x (default: --width)");
  app.add_option("--image-height", o.image_height, "iResolution.y (default: --height)");
  app.add_option("--x0", o.x0, "fragCoord.x of the first column minus 0.5");
  app.add_option("--y0", o.y0, "fragCoord.y of the bottom row minus 0.5");
  app.add_option("--stride-x", o.stride_x, "pixels between sampled columns");
  app.add_option("--stride-y", o.stride_y, "pixels between sampled rows");
  app.add_option("--time", o.time, "iTime");
  app.add_option("--time-delta", o.time_delta, "iTimeDelta");
  app.add_option("--frame", o.frame, "iFrame");
  app.add_option("--mouse", o.mouse, "iMouse (4 values)")->expected(4);
  app.add_option("--out", o.out, "raw float32 RGBA output file");
  app.add_option("--png", o.png, "8-bit PNG preview");
  app.add_option("--texture", o.textures, "bind an 8-bit PNG as iChannelN: N=FILE (repeatable)");
  app.add_option("--repeat", o.repeat, "time N renders after a warm-up; print the median ms")
      ->check(CLI::Range(0, 100000));
  app.add_flag("--verbose", o.verbose, "print the GL renderer string to stderr");
  CLI11_PARSE(app, argc, argv);

  st::tools::WrappedShader wrapped = st::tools::wrap_shadertoy_source(read_text(o.shader));
  if (!wrapped.error.empty()) fail(o.shader + ": " + wrapped.error);

  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0,
                         OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  OSMesaContext context = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!context) fail("OSMesa cannot create a GL 3.3 core context (GALLIUM_DRIVER=" +
                     std::string(getenv("GALLIUM_DRIVER") ? getenv("GALLIUM_DRIVER") : "") + ")",
                     kExitNoContext);
  // OSMesa needs a bound colour buffer; the real target is the float FBO below.
  std::vector<unsigned char> window_buffer(4 * 4 * 4);
  if (!OSMesaMakeCurrent(context, window_buffer.data(), GL_UNSIGNED_BYTE, 4, 4))
    fail("OSMesaMakeCurrent failed", kExitNoContext);

  if (o.verbose)
    std::fprintf(stderr, "mesa_render: %s, %s\n", reinterpret_cast<const char*>(glGetString(GL_RENDERER)),
                 reinterpret_cast<const char*>(glGetString(GL_VERSION)));
  GLuint program = link_program(wrapped.fragment_source, o.shader);

  GLuint texture = 0, framebuffer = 0, vertex_array = 0;
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, o.width, o.height, 0, GL_RGBA, GL_FLOAT, nullptr);
  glGenFramebuffers(1, &framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    fail("float32 RGBA framebuffer is not supported by this Mesa driver");
  glGenVertexArrays(1, &vertex_array);
  glBindVertexArray(vertex_array);
  glViewport(0, 0, o.width, o.height);
  glDisable(GL_DITHER);
  set_uniforms(program, o);
  bind_textures(program, o.textures);

  draw_and_finish();  // also the warm-up: llvmpipe JIT-compiles the shader on first draw
  if (o.repeat > 0) {
    std::vector<double> ms;
    for (int i = 0; i < o.repeat; ++i) {
      auto t0 = std::chrono::steady_clock::now();
      draw_and_finish();
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                       .count());
    }
    std::sort(ms.begin(), ms.end());
    std::printf("median_ms %.3f\n", ms[ms.size() / 2]);
  }

  std::vector<float> rgba(static_cast<size_t>(o.width) * o.height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, o.width, o.height, GL_RGBA, GL_FLOAT, rgba.data());
  if (GLenum e = glGetError(); e != GL_NO_ERROR) fail("GL error " + std::to_string(e));

  if (!o.out.empty()) write_atomically(o.out, rgba.data(), rgba.size() * sizeof(float));
  if (!o.png.empty()) write_png(o.png, rgba, o.width, o.height);
  OSMesaDestroyContext(context);
  return 0;
}
