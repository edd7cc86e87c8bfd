#include "apps/lib/shader_settings.h"

#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace st {

namespace {

using nlohmann::json;

// Reads typed values out of one JSON object, naming the file and the dotted key path in
// every error, and refusing keys it was not asked about (typos must not pass silently).
class ObjectReader {
 public:
  ObjectReader(const std::string& file, std::string path, const json& object)
      : file_(file), path_(std::move(path)), object_(object) {
    if (!object_.is_object()) fail(path_.empty() ? "the top level" : path_, "expected an object");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::runtime_error(file_ + ": " + key + ": " + what);
  }
  std::string key(std::string_view name) const {
    return path_.empty() ? std::string(name) : path_ + "." + std::string(name);
  }
  bool has(std::string_view name) const { return object_.contains(name); }
  const json& get(std::string_view name) const {
    if (!has(name)) fail(key(name), "missing");
    return object_.at(std::string(name));
  }
  ObjectReader object(std::string_view name) const { return ObjectReader(file_, key(name), get(name)); }

  double number(std::string_view name) const {
    const json& v = get(name);
    if (!v.is_number()) fail(key(name), "expected a number");
    return v.get<double>();
  }
  double number(std::string_view name, double fallback) const { return has(name) ? number(name) : fallback; }
  int integer(std::string_view name, int fallback) const {
    if (!has(name)) return fallback;
    const json& v = get(name);
    if (!v.is_number_integer()) fail(key(name), "expected an integer");
    return v.get<int>();
  }
  std::string string(std::string_view name) const {
    const json& v = get(name);
    if (!v.is_string()) fail(key(name), "expected a string");
    return v.get<std::string>();
  }
  glm::vec3 vec3(std::string_view name) const {
    const json& v = get(name);
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
      fail(key(name), "expected [x, y, z] numbers");
    return {v[0].get<float>(), v[1].get<float>(), v[2].get<float>()};
  }
  glm::vec3 vec3(std::string_view name, glm::vec3 fallback) const { return has(name) ? vec3(name) : fallback; }
  ValueRange range(std::string_view name) const {
    const json& v = get(name);
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      fail(key(name), "expected [min, max] numbers");
    ValueRange r{v[0].get<float>(), v[1].get<float>()};
    if (!(r.min <= r.max)) fail(key(name), "expected min <= max");
    return r;
  }
  std::vector<std::string> strings(std::string_view name) const {
    const json& v = get(name);
    if (!v.is_array()) fail(key(name), "expected an array of strings");
    std::vector<std::string> out;
    for (const json& s : v) {
      if (!s.is_string()) fail(key(name), "expected an array of strings");
      out.push_back(s.get<std::string>());
    }
    return out;
  }
  void only(std::initializer_list<std::string_view> allowed) const {
    for (auto it = object_.begin(); it != object_.end(); ++it) {
      bool ok = false;
      for (std::string_view a : allowed) ok = ok || it.key() == a;
      if (!ok) fail(key(it.key()), "unknown key");
    }
  }

 private:
  const std::string& file_;
  std::string path_;
  const json& object_;
};

std::string resolve(const std::string& json_path, const std::string& relative) {
  const std::filesystem::path base = std::filesystem::path(json_path).parent_path();
  return (base / relative).lexically_normal().string();
}

GeometrySettings read_geometry(const ObjectReader& g) {
  GeometrySettings geo;
  const std::string type = g.string("type");
  if (type == "none") {
    g.only({"type"});
    geo.kind = GeometryKind::None;
  } else if (type == "plane") {
    g.only({"type", "normal", "offset"});
    geo.kind = GeometryKind::Plane;
    geo.plane_normal = g.vec3("normal", geo.plane_normal);
    geo.plane_offset = float(g.number("offset", 0.0));
  } else if (type == "sphere") {
    g.only({"type", "center", "radius"});
    geo.kind = GeometryKind::Sphere;
    geo.sphere_center = g.vec3("center", geo.sphere_center);
    geo.sphere_radius = float(g.number("radius"));
  } else if (type == "mesh") {
    g.only({"type", "file"});
    geo.kind = GeometryKind::Mesh;
    geo.mesh_path = g.string("file");
  } else {
    g.fail(g.key("type"), "unknown geometry '" + type + "' (expected none, plane, sphere or mesh)");
  }
  return geo;
}

CameraDistribution read_camera(const ObjectReader& c) {
  CameraDistribution cam;
  const std::string mode = c.string("mode");
  if (!parse_camera_mode(mode, cam.mode))
    c.fail(c.key("mode"), "unknown camera mode '" + mode +
                              "' (expected plane_random, trippy_topdown, mandelbulb_box, gear, oceanic or "
                              "venice_canal)");
  const std::string fov = c.string("fov");
  if (fov == "regular") cam.fov = FovMode::Regular;
  else if (fov == "small") cam.fov = FovMode::Small;
  else if (fov == "small_separable") cam.fov = FovMode::SmallSeparable;
  else c.fail(c.key("fov"), "unknown fov '" + fov + "' (expected regular, small or small_separable)");
  c.only({"mode", "fov", "train", "validation", "test_similar", "test_closer", "test_farther", "min_radius",
          "look_jitter", "look_at", "look_at_jitter", "min_abs_x", "min_y", "sun_dir", "path_max"});

  cam.min_radius = float(c.number("min_radius", cam.min_radius));
  cam.look_jitter = float(c.number("look_jitter", cam.look_jitter));
  cam.look_at = c.vec3("look_at", cam.look_at);
  cam.look_at_jitter = c.vec3("look_at_jitter", cam.look_at_jitter);
  cam.min_abs_x = float(c.number("min_abs_x", cam.min_abs_x));
  cam.min_y = float(c.number("min_y", cam.min_y));
  cam.sun_dir = c.vec3("sun_dir", cam.sun_dir);
  cam.path_max = float(c.number("path_max", cam.path_max));

  for (std::string_view split : kCameraSplits) {
    const ObjectReader s = c.object(split);
    CameraSplitRanges r;
    switch (cam.mode) {
      case CameraMode::TrippyTopDown:
        s.only({"z"});
        r.z = s.range("z");
        break;
      case CameraMode::VeniceCanal:
        s.only({"y_offset"});
        r.y_offset = s.range("y_offset");
        break;
      default:
        s.only({"x", "y", "z"});
        r.x = s.range("x");
        r.y = s.range("y");
        r.z = s.range("z");
        break;
    }
    if ((cam.mode == CameraMode::PlaneRandom || cam.mode == CameraMode::TrippyTopDown) && !(r.z.min > 0))
      s.fail(s.key("z"), "expected a positive range (z is drawn uniform in 1/z)");
    cam.splits.emplace(std::string(split), r);
  }
  return cam;
}

}  // namespace

ShaderSettings parse_shader_settings(std::string_view json_text, const std::string& json_path) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    // nlohmann's message names the byte offset; keep it, drop its "[json.exception...]" prefix.
    std::string what = e.what();
    const size_t pos = what.find("parse error");
    throw std::runtime_error(json_path + ": invalid JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
  }
  const ObjectReader top(json_path, "", doc);
  top.only({"shader", "simplified", "geometry", "light_dir", "textures", "camera", "time", "image", "reference",
            "input_sigma", "aux", "rgbx_channels", "reference_trace_length", "trace"});

  ShaderSettings s;
  s.json_path = json_path;
  s.name = std::filesystem::path(json_path).stem().string();
  s.shader_path = resolve(json_path, top.string("shader"));
  if (top.has("simplified")) s.simplified_path = resolve(json_path, top.string("simplified"));

  s.scene.geometry = read_geometry(top.object("geometry"));
  if (s.scene.geometry.kind == GeometryKind::Mesh)
    s.scene.geometry.mesh_path = resolve(json_path, s.scene.geometry.mesh_path);
  if (top.has("light_dir")) {
    const glm::vec3 l = top.vec3("light_dir");
    if (glm::length(l) == 0.0f) top.fail("light_dir", "expected a non-zero vector");
    s.scene.light_dir = glm::normalize(l);
  }
  if (top.has("textures")) {
    const ObjectReader t = top.object("textures");
    t.only({"iChannel0", "iChannel1", "iChannel2", "iChannel3"});
    for (int i = 0; i < 4; ++i) {
      const std::string channel = "iChannel" + std::to_string(i);
      if (t.has(channel)) s.scene.textures[size_t(i)] = resolve(json_path, t.string(channel));
    }
  }

  s.camera = read_camera(top.object("camera"));
  const ObjectReader time = top.object("time");
  time.only({"min", "max"});
  s.camera.time = {float(time.number("min")), float(time.number("max"))};
  if (!(s.camera.time.min <= s.camera.time.max)) time.fail("time", "expected min <= max");

  if (top.has("image")) {
    const ObjectReader image = top.object("image");
    image.only({"width", "height"});
    s.image_width = image.integer("width", s.image_width);
    s.image_height = image.integer("height", s.image_height);
    if (s.image_width <= 0 || s.image_height <= 0) image.fail("image", "expected positive width and height");
  }
  s.camera.image_width = s.image_width;
  s.camera.image_height = s.image_height;
  if (top.has("reference")) {
    const ObjectReader ref = top.object("reference");
    ref.only({"spp", "sigma"});
    s.reference_spp = ref.integer("spp", s.reference_spp);
    s.reference_sigma = float(ref.number("sigma", s.reference_sigma));
    if (s.reference_spp <= 0) ref.fail(ref.key("spp"), "expected a positive sample count");
  }
  s.input_sigma = float(top.number("input_sigma", s.input_sigma));
  s.aux = top.strings("aux");
  s.rgbx_channels = top.integer("rgbx_channels", 0);
  if (s.rgbx_channels < 3) top.fail("rgbx_channels", "expected an integer >= 3 (RGB + aux components)");
  if (top.has("reference_trace_length")) {
    const ObjectReader len = top.object("reference_trace_length");
    len.only({"full", "simplified"});
    s.reference_trace_length = len.integer("full", 0);
    s.reference_trace_length_simplified = len.integer("simplified", 0);
  }
  if (top.has("trace")) {
    const ObjectReader trace = top.object("trace");
    trace.only({"every_nth", "strategy"});
    s.trace_every_nth = trace.integer("every_nth", 1);
    if (s.trace_every_nth < 1) trace.fail(trace.key("every_nth"), "expected a positive integer");
    if (trace.has("strategy")) s.trace_strategy = trace.string("strategy");
  }
  return s;
}

ShaderSettings load_shader_settings(const std::string& json_path) {
  std::ifstream in(json_path, std::ios::binary);
  if (!in) throw std::runtime_error(json_path + ": cannot open shader settings");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_shader_settings(text.str(), json_path);
}

std::string settings_path_for_shader(const std::string& shader_path) {
  std::filesystem::path p(shader_path);
  std::string stem = p.stem().string();
  const std::string suffix = "_simplified";
  if (stem.size() > suffix.size() && stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0)
    stem.resize(stem.size() - suffix.size());
  return (p.parent_path() / (stem + ".json")).string();
}

}  // namespace st
