// Ray-scene intersection: the reference's analytic plane, Embree sphere and OBJ mesh.
#include "runtime/geometry.h"

#include <gtest/gtest.h>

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
  EXPECT_EQ(h.distance, -o.z / d.z);  // REFERENCE_IMPL §2.4, bit for bit
  EXPECT_EQ(h.position, o + h.distance * d);
  EXPECT_EQ(h.uv, glm::vec2(h.position.x, h.position.y));
  EXPECT_EQ(h.normal, glm::vec3(0, 0, 1));
  EXPECT_NEAR(h.position.z, 0.0f, 1e-5f);
  EXPECT_FALSE(g.intersect(o, -d).hit);                      // t < 0
  EXPECT_FALSE(g.intersect(o, glm::vec3(1, 0, 0)).hit);      // parallel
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

TEST(Geometry, ObjErrorsNameFileAndLine) {
  try {
    load_obj(kData + "bad_index.obj");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad_index.obj:4:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_obj(kData + "no_such_mesh.obj"), std::runtime_error);
  GeometrySettings s;
  s.kind = GeometryKind::Sphere;
  s.sphere_radius = 0;
  EXPECT_THROW(SceneGeometry{s}, std::runtime_error);
}

}  // namespace
}  // namespace st
