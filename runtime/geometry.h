// Scene geometry for the per-pixel inputs (hitMask, hitPosition, hitNormal, hitUV,
// hitDistance): an analytic plane (the reference implementation's formula), or a sphere or
// triangle mesh (OBJ) intersected with Embree 3.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "runtime/render.h"

namespace st {

struct RayHit {
  bool hit = false;
  glm::vec3 position{0.0f};  // world-space hit point
  glm::vec3 normal{0.0f};    // unit geometric normal: the plane's own normal; for a sphere
                             // or mesh, facing the ray's origin
  glm::vec2 uv{0.0f};        // surface parameterisation
  float distance = 0.0f;     // ray parameter t (rayDir is unit length, so a distance)
};

// A triangle mesh as read from an OBJ file (positions, optional texture coordinates).
struct TriangleMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec2> texcoords;       // may be empty
  std::vector<glm::uvec3> triangles;      // position indices
  std::vector<glm::uvec3> tex_triangles;  // texcoord indices (empty when no texcoords)
};

// Reads `v`, `vt` and `f` records (polygons are fanned into triangles, negative indices are
// relative); other records are ignored. Throws std::runtime_error "path:line: ..." on a
// missing file, malformed record or out-of-range index, or a mesh without triangles.
TriangleMesh load_obj(const std::string& path);

class SceneGeometry {
 public:
  // Throws std::runtime_error on a bad mesh, invalid sphere radius or zero plane normal.
  explicit SceneGeometry(const GeometrySettings& settings);
  ~SceneGeometry();
  SceneGeometry(const SceneGeometry&) = delete;
  SceneGeometry& operator=(const SceneGeometry&) = delete;

  GeometryKind kind() const { return settings_.kind; }
  // Nearest hit with t >= 0 along origin + t * dir (dir unit length). Thread-safe.
  // Plane: t = (offset - n.o) / (n.d), which for the default plane z = 0 is the reference
  // implementation's t = -o_z / d_z; uv = the hit's coordinates in the plane's tangent
  // basis ((x, y) for z = 0). Sphere: uv = (longitude, latitude) / (2 pi, pi).
  // Mesh: uv interpolated from `vt` when present, else the barycentric (u, v).
  RayHit intersect(const glm::vec3& origin, const glm::vec3& dir) const;

  // The per-pixel hit inputs of `count` rays from one origin, directions (dx, dy, dz)[i],
  // into the planes of `out` (each null where not wanted): intersect()'s values bit for
  // bit (0 where a ray misses). The plane in loops that vectorise; Embree ray by ray.
  struct HitPlanes {
    float* mask = nullptr;
    float* position[3] = {};
    float* normal[3] = {};
    float* uv[2] = {};
    float* distance = nullptr;
  };
  void intersect_rays(const glm::vec3& origin, const float* dx, const float* dy, const float* dz, size_t count,
                      const HitPlanes& out) const;

 private:
  GeometrySettings settings_;
  glm::vec3 plane_tangent_{1, 0, 0}, plane_bitangent_{0, 1, 0};
  TriangleMesh mesh_;
  struct Embree;
  std::unique_ptr<Embree> embree_;
};

}  // namespace st
