#include "runtime/geometry.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <embree3/rtcore.h>

#include "runtime/input_file.h"

namespace st {

namespace {

[[noreturn]] void obj_error(const std::string& path, int line, const std::string& what) {
  throw std::runtime_error(path + ":" + std::to_string(line) + ": error: " + what);
}

// OBJ index (1-based, or negative = relative to the end) to a 0-based index.
uint32_t resolve_obj_index(long index, size_t count, const std::string& path, int line) {
  const long resolved = index > 0 ? index - 1 : long(count) + index;
  if (index == 0 || resolved < 0 || resolved >= long(count))
    obj_error(path, line, "face index " + std::to_string(index) + " out of range (" + std::to_string(count) +
                              " defined)");
  return uint32_t(resolved);
}

}  // namespace

TriangleMesh load_obj(const std::string& path) {
  require_input_file(path, "mesh", uintmax_t(1) << 30);
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": error: cannot open mesh file");
  TriangleMesh mesh;
  std::string line;
  int line_no = 0;
  bool any_texcoord_face = false, any_plain_face = false;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream is(line);
    std::string tag;
    if (!(is >> tag) || tag[0] == '#') continue;
    if (tag == "v") {
      glm::vec3 p;
      if (!(is >> p.x >> p.y >> p.z)) obj_error(path, line_no, "expected 'v x y z'");
      mesh.positions.push_back(p);
    } else if (tag == "vt") {
      glm::vec2 t;
      if (!(is >> t.x >> t.y)) obj_error(path, line_no, "expected 'vt u v'");
      mesh.texcoords.push_back(t);
    } else if (tag == "f") {
      std::vector<uint32_t> pos, tex;
      std::string corner;
      while (is >> corner) {
        // v, v/vt, v//vn or v/vt/vn
        const size_t slash = corner.find('/');
        try {
          size_t used = 0;
          const long v = std::stol(corner.substr(0, slash), &used);
          if (used != (slash == std::string::npos ? corner.size() : slash)) throw std::invalid_argument("");
          pos.push_back(resolve_obj_index(v, mesh.positions.size(), path, line_no));
          if (slash != std::string::npos && slash + 1 < corner.size() && corner[slash + 1] != '/') {
            const size_t end = corner.find('/', slash + 1);
            const long t = std::stol(corner.substr(slash + 1, end == std::string::npos ? end : end - slash - 1));
            tex.push_back(resolve_obj_index(t, mesh.texcoords.size(), path, line_no));
          }
        } catch (const std::logic_error&) {
          obj_error(path, line_no, "malformed face corner '" + corner + "'");
        }
      }
      if (pos.size() < 3) obj_error(path, line_no, "a face needs at least 3 corners");
      const bool textured = tex.size() == pos.size();
      if (!tex.empty() && !textured) obj_error(path, line_no, "texture coordinates on some corners only");
      (textured ? any_texcoord_face : any_plain_face) = true;
      for (size_t k = 1; k + 1 < pos.size(); ++k) {
        mesh.triangles.push_back({pos[0], pos[k], pos[k + 1]});
        if (textured) mesh.tex_triangles.push_back({tex[0], tex[k], tex[k + 1]});
      }
    }
  }
  if (mesh.triangles.empty()) throw std::runtime_error(path + ": error: mesh has no faces");
  // Mixed faces: texture coordinates cannot be used consistently, so use none.
  if (any_texcoord_face && any_plain_face) mesh.tex_triangles.clear();
  if (mesh.tex_triangles.empty()) mesh.texcoords.clear();
  return mesh;
}

struct SceneGeometry::Embree {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Embree() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

SceneGeometry::SceneGeometry(const GeometrySettings& settings) : settings_(settings) {
  switch (settings.kind) {
    case GeometryKind::None: return;
    case GeometryKind::Plane: {
      const float len = glm::length(settings.plane_normal);
      if (!(len > 0) || !std::isfinite(len)) throw std::runtime_error("plane geometry: the normal must be non-zero");
      settings_.plane_normal /= len;
      const glm::vec3 n = settings_.plane_normal;
      const glm::vec3 helper = std::abs(n.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
      plane_tangent_ = glm::normalize(glm::cross(helper, n));
      plane_bitangent_ = glm::cross(n, plane_tangent_);
      return;
    }
    case GeometryKind::Sphere:
      if (!(settings.sphere_radius > 0) || !std::isfinite(settings.sphere_radius))
        throw std::runtime_error("sphere geometry: the radius must be positive");
      break;
    case GeometryKind::Mesh: mesh_ = load_obj(settings.mesh_path); break;
  }
  embree_ = std::make_unique<Embree>();
  embree_->device = rtcNewDevice(nullptr);
  if (!embree_->device) throw std::runtime_error("Embree: cannot create a device");
  embree_->scene = rtcNewScene(embree_->device);
  // Robust mode: rays grazing shared triangle edges must not slip through the mesh.
  rtcSetSceneFlags(embree_->scene, RTC_SCENE_FLAG_ROBUST);
  RTCGeometry geom;
  if (settings.kind == GeometryKind::Sphere) {
    geom = rtcNewGeometry(embree_->device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    auto* p = static_cast<float*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
    p[0] = settings.sphere_center.x, p[1] = settings.sphere_center.y, p[2] = settings.sphere_center.z;
    p[3] = settings.sphere_radius;
  } else {
    geom = rtcNewGeometry(embree_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh_.positions.size()));
    for (size_t i = 0; i < mesh_.positions.size(); ++i)
      v[3 * i] = mesh_.positions[i].x, v[3 * i + 1] = mesh_.positions[i].y, v[3 * i + 2] = mesh_.positions[i].z;
    auto* t = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(uint32_t), mesh_.triangles.size()));
    for (size_t i = 0; i < mesh_.triangles.size(); ++i)
      t[3 * i] = mesh_.triangles[i].x, t[3 * i + 1] = mesh_.triangles[i].y, t[3 * i + 2] = mesh_.triangles[i].z;
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(embree_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(embree_->scene);
}

SceneGeometry::~SceneGeometry() = default;

RayHit SceneGeometry::intersect(const glm::vec3& origin, const glm::vec3& dir) const {
  RayHit h;
  switch (settings_.kind) {
    case GeometryKind::None: return h;
    case GeometryKind::Plane: {
      const glm::vec3 n = settings_.plane_normal;
      const float t = (settings_.plane_offset - glm::dot(n, origin)) / glm::dot(n, dir);
      if (!(t >= 0) || !std::isfinite(t)) return h;
      h.hit = true;
      h.distance = t;
      h.position = origin + t * dir;
      h.normal = n;  // constant, as the reference's plane shaders receive it
      h.uv = {glm::dot(h.position, plane_tangent_), glm::dot(h.position, plane_bitangent_)};
      return h;
    }
    case GeometryKind::Sphere:
    case GeometryKind::Mesh: break;
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray.org_x = origin.x, rh.ray.org_y = origin.y, rh.ray.org_z = origin.z;
  rh.ray.dir_x = dir.x, rh.ray.dir_y = dir.y, rh.ray.dir_z = dir.z;
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xffffffffu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(embree_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  h.hit = true;
  h.distance = rh.ray.tfar;
  h.position = origin + h.distance * dir;
  if (settings_.kind == GeometryKind::Sphere) {
    // The exact normal of the sphere rather than Embree's (equal up to rounding).
    h.normal = glm::normalize(h.position - settings_.sphere_center);
    h.uv = {std::atan2(h.normal.y, h.normal.x) / (2.0f * std::numbers::pi_v<float>) + 0.5f,
            std::acos(glm::clamp(h.normal.z, -1.0f, 1.0f)) / std::numbers::pi_v<float>};
    if (glm::dot(h.normal, dir) > 0) h.normal = -h.normal;  // ray from inside
    return h;
  }
  h.normal = glm::normalize(glm::vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
  if (glm::dot(h.normal, dir) > 0) h.normal = -h.normal;
  const float u = rh.hit.u, v = rh.hit.v;
  if (mesh_.tex_triangles.empty()) {
    h.uv = {u, v};
  } else {
    const glm::uvec3 tt = mesh_.tex_triangles[rh.hit.primID];
    h.uv = (1 - u - v) * mesh_.texcoords[tt.x] + u * mesh_.texcoords[tt.y] + v * mesh_.texcoords[tt.z];
  }
  return h;
}

void SceneGeometry::intersect_rays(const glm::vec3& origin, const float* dx, const float* dy, const float* dz,
                                   size_t count, const HitPlanes& out) const {
  auto put = [](float* plane, size_t i, float v) {
    if (plane) plane[i] = v;
  };
  if (settings_.kind != GeometryKind::Plane) {
    for (size_t i = 0; i < count; ++i) {
      const RayHit h = intersect(origin, {dx[i], dy[i], dz[i]});
      put(out.mask, i, h.hit ? 1.0f : 0.0f);
      for (int c = 0; c < 3; ++c) {
        put(out.position[c], i, h.position[c]);
        put(out.normal[c], i, h.normal[c]);
      }
      put(out.uv[0], i, h.uv.x);
      put(out.uv[1], i, h.uv.y);
      put(out.distance, i, h.distance);
    }
    return;
  }
  // intersect()'s plane case in blocks, field by field (plain loops that vectorise); a
  // miss is 0 in every field, as in RayHit{}.
  const glm::vec3 n = settings_.plane_normal, tu = plane_tangent_, tv = plane_bitangent_;
  const float numerator = settings_.plane_offset - glm::dot(n, origin);
  constexpr size_t kBlock = 256;
  float t[kBlock], hit[kBlock], p[3][kBlock];
  const float* d[3] = {dx, dy, dz};
  for (size_t start = 0; start < count; start += kBlock) {
    const size_t m = std::min(kBlock, count - start);
    for (size_t i = 0; i < m; ++i) {
      const size_t k = start + i;
      const float tk = numerator / (n.x * dx[k] + n.y * dy[k] + n.z * dz[k]);
      hit[i] = tk >= 0 && tk <= std::numeric_limits<float>::max() ? 1.0f : 0.0f;  // not: t < 0, Inf, NaN
      t[i] = hit[i] != 0 ? tk : 0.0f;
    }
    for (int c = 0; c < 3; ++c)
      for (size_t i = 0; i < m; ++i) p[c][i] = hit[i] != 0 ? origin[c] + t[i] * d[c][start + i] : 0.0f;
    auto store = [&](float* plane, auto&& value) {
      if (plane)
        for (size_t i = 0; i < m; ++i) plane[start + i] = value(i);
    };
    store(out.mask, [&](size_t i) { return hit[i]; });
    for (int c = 0; c < 3; ++c) {
      store(out.position[c], [&](size_t i) { return p[c][i]; });
      store(out.normal[c], [&](size_t i) { return hit[i] != 0 ? n[c] : 0.0f; });
    }
    store(out.uv[0], [&](size_t i) { return hit[i] != 0 ? p[0][i] * tu.x + p[1][i] * tu.y + p[2][i] * tu.z : 0.0f; });
    store(out.uv[1], [&](size_t i) { return hit[i] != 0 ? p[0][i] * tv.x + p[1][i] * tv.y + p[2][i] * tv.z : 0.0f; });
    store(out.distance, [&](size_t i) { return t[i]; });
  }
}

}  // namespace st
