// BulletScene: what a developer would pick instead of Embree. The same mesh as a static
// btBvhTriangleMeshShape (quantized BVH) in a btCollisionWorld, queried with rayTest and
// ClosestRayResultCallback, the way Bullet's own character controllers probe the ground.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "server/core/ground_query.h"
#include "server/level/mesh_data.h"

class btCollisionWorld;
class btCollisionObject;
class btBvhTriangleMeshShape;
class btTriangleIndexVertexArray;
class btDefaultCollisionConfiguration;
class btCollisionDispatcher;
class btBroadphaseInterface;

namespace footfall::bench {

class BulletScene {
 public:
  explicit BulletScene(const level::MeshData& mesh);
  ~BulletScene();
  BulletScene(const BulletScene&) = delete;
  BulletScene& operator=(const BulletScene&) = delete;

  // Traces every ray (origin + direction * max_distance_m; layer masks are ignored: one
  // object); returns how many hit.
  uint64_t RayTest(std::span<const core::GroundRay> rays);

 private:
  std::vector<int> indices_;
  std::vector<float> vertices_;
  std::unique_ptr<btTriangleIndexVertexArray> arrays_;
  std::unique_ptr<btBvhTriangleMeshShape> shape_;
  std::unique_ptr<btCollisionObject> object_;
  std::unique_ptr<btDefaultCollisionConfiguration> configuration_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btBroadphaseInterface> broadphase_;
  std::unique_ptr<btCollisionWorld> world_;
};

}  // namespace footfall::bench
