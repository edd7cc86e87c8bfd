// Ray-scene intersection: the reference's analytic plane, Embree sphere and OBJ mesh.
#include "runtime/geometry.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <vector>

namespace st {
namespace {

const std::string kData = std::string(SHADETRACE_SOURCE_DIR) + "/tests/runtime/data/";

TEST(Geometry, NoneNeverHits) {
  SceneGeometry g(GeometrySettings{});
  EXPECT_FALSE(g.intersect({0, 0, 5}, {0, 0, -1}).hit);
}

TEST(Geometry, DefaultPlaneIsTheReferenceFormula) {
  GeometrySettings s;
  s.kind = GeometryKind::Plane;
  SceneGeometry g(s);
  const glm::vec3 o(1.5f, -2.0f, 10.0f), d = glm::normalize(glm::vec3(0.1f, 0.2f, -1.0f));
  const RayHit h = g.intersect(o, d);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.distance, -o.z / d.z);  // docs/REPRODUCTION.md §12, bit for bit
  EXPECT_EQ(h.position, o + h.distance * d);
  EXPECT_EQ(h.uv, glm::vec2(h.position.x, h.position.y));
  EXPECT_EQ(h.normal, glm::vec3(0, 0, 1));
  EXPECT_NEAR(h.position.z, 0.0f, 1e-5f);
  // Misses report distance 0, not the raw t (shaders/README.md says why).
  const RayHit behind = g.intersect(o, -d), parallel = g.intersect(o, glm::vec3(1, 0, 0));
  EXPECT_FALSE(behind.hit);  // t < 0
  EXPECT_EQ(behind.distance, 0.0f);
  EXPECT_FALSE(parallel.hit);
  EXPECT_EQ(parallel.distance, 0.0f);
}

TEST(Geometry, TiltedPlane) {
  GeometrySettings s;
  s.kind = GeometryKind::Plane;
  s.plane_normal = {0, 2, 0};  // normalised by the constructor: y = 3
  s.plane_offset = 3;
  SceneGeometry g(s);
  const RayHit h = g.intersect({0, 10, 0}, {0, -1, 0});
  ASSERT_TRUE(h.hit);
  EXPECT_FLOAT_EQ(h.distance, 7.0f);
  EXPECT_FLOAT_EQ(h.position.y, 3.0f);
  EXPECT_EQ(h.normal, glm::vec3(0, 1, 0));
}

TEST(Geometry, SphereHitsFromOutsideAndInside) {
  GeometrySettings s;
  s.kind = GeometryKind::Sphere;
  s.sphere_center = {0, 0, 2};
  s.sphere_radius = 1;
  SceneGeometry g(s);
  RayHit h = g.intersect({0, 0, -3}, {0, 0, 1});
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance, 4.0f, 1e-4f);
  EXPECT_NEAR(h.normal.z, -1.0f, 1e-5f);
  EXPECT_NEAR(h.uv.y, 1.0f, 1e-3f);  // the south pole (latitude pi)
  EXPECT_FALSE(g.intersect({0, 0, -3}, {0, 1, 0}).hit);
  EXPECT_FALSE(g.intersect({0, 1.01f, -3}, {0, 0, 1}).hit);
  h = g.intersect({0, 0, 2}, {1, 0, 0});  // from the centre
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance, 1.0f, 1e-4f);
  EXPECT_NEAR(h.normal.x, -1.0f, 1e-5f);  // faces the ray origin
}

TEST(Geometry, ObjMeshWithTextureCoordinates) {
  GeometrySettings s;
  s.kind = GeometryKind::Mesh;
  s.mesh_path = kData + "quad.obj";
  SceneGeometry g(s);
  const RayHit h = g.intersect({0.25f, 0.75f, 2}, {0, 0, -1});
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance, 2.0f, 1e-5f);
  EXPECT_NEAR(h.uv.x, 0.25f, 1e-5f);
  EXPECT_NEAR(h.uv.y, 0.75f, 1e-5f);
  EXPECT_NEAR(h.normal.z, 1.0f, 1e-6f);
  EXPECT_FALSE(g.intersect({1.5f, 0.5f, 2}, {0, 0, -1}).hit);
  const RayHit below = g.intersect({0.5f, 0.5f, -1}, {0, 0, 1});
  ASSERT_TRUE(below.hit);
  EXPECT_NEAR(below.normal.z, -1.0f, 1e-6f);
}

// The batched form against intersect(), bit for bit, for every field: the default and a
// tilted plane (hits, rays away from it, parallel rays: t = +-Inf or NaN, and t = -0), a
// sphere (Embree) and no geometry; every field requested, then only some.
TEST(Geometry, IntersectRaysEqualsIntersectBitForBit) {
  std::vector<GeometrySettings> scenes(4);
  scenes[0].kind = GeometryKind::Plane;
  scenes[1].kind = GeometryKind::Plane;
  scenes[1].plane_normal = {0.3f, 1.0f, -0.2f};
  scenes[1].plane_offset = -1.5f;
  scenes[2].kind = GeometryKind::Sphere;
  scenes[2].sphere_center = {0, 0, -3};
  scenes[2].sphere_radius = 3.0f;
  const size_t n = 700;  // more than one internal block of 256
  std::vector<float> dx(n), dy(n), dz(n);
  uint32_t state = 7;
  auto uniform = [&] { return float((state = state * 1664525u + 1013904223u) >> 8) * 0x1p-24f * 2.0f - 1.0f; };
  for (size_t i = 0; i < n; ++i) {
    glm::vec3 d = glm::normalize(glm::vec3(uniform(), uniform(), uniform() - 0.3f));
    if (i % 50 == 0) d = {1, 0, 0};         // parallel to the default plane
    if (i % 50 == 1) d = {0, 0, -0.0f};     // a zero direction
    dx[i] = d.x, dy[i] = d.y, dz[i] = d.z;
  }
  for (const GeometrySettings& settings : scenes) {
    SceneGeometry g(settings);
    for (const glm::vec3 origin : {glm::vec3(0.5f, -1.0f, 3.0f), glm::vec3(0.0f, 0.0f, 0.0f)}) {
      std::vector<std::vector<float>> planes(12, std::vector<float>(n, 42.0f));
      SceneGeometry::HitPlanes out;
      out.mask = planes[0].data();
      for (int c = 0; c < 3; ++c) {
        out.position[c] = planes[1 + c].data();
        out.normal[c] = planes[4 + c].data();
      }
      out.uv[0] = planes[7].data(), out.uv[1] = planes[8].data(), out.distance = planes[9].data();
      g.intersect_rays(origin, dx.data(), dy.data(), dz.data(), n, out);
      size_t hits = 0;
      for (size_t i = 0; i < n; ++i) {
        const RayHit h = g.intersect(origin, {dx[i], dy[i], dz[i]});
        hits += h.hit;
        const float want[10] = {h.hit ? 1.0f : 0.0f, h.position.x, h.position.y, h.position.z, h.normal.x,
                                h.normal.y, h.normal.z, h.uv.x, h.uv.y, h.distance};
        for (int f = 0; f < 10; ++f)
          ASSERT_EQ(std::bit_cast<uint32_t>(planes[size_t(f)][i]), std::bit_cast<uint32_t>(want[f]))
              << "scene " << int(settings.kind) << " ray " << i << " field " << f;
      }
      if (settings.kind != GeometryKind::None) {
        EXPECT_GT(hits, n / 20) << int(settings.kind);
      }
      // Only distance and uv.y wanted: the other planes are not touched.
      std::vector<float> only_distance(n), only_v(n);
      SceneGeometry::HitPlanes some;
      some.distance = only_distance.data();
      some.uv[1] = only_v.data();
      g.intersect_rays(origin, dx.data(), dy.data(), dz.data(), n, some);
      EXPECT_EQ(only_distance, planes[9]);
      EXPECT_EQ(only_v, planes[8]);
    }
  }
}

TEST(Geometry, ObjErrorsNameFileAndLine) {
  try {
    load_obj(kData + "bad_index.obj");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad_index.obj:4:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_obj(kData + "no_such_mesh.obj"), std::runtime_error);
  // /dev/zero would be read without end (its "lines" never end); refused before reading.
  try {
    load_obj("/dev/zero");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("must be a regular file"), std::string::npos) << e.what();
  }
  GeometrySettings s;
  s.kind = GeometryKind::Sphere;
  s.sphere_radius = 0;
  EXPECT_THROW(SceneGeometry{s}, std::runtime_error);
}

}  // namespace
}  // namespace st
