#include "tests/bench/bullet_scene.h"

#include <btBulletCollisionCommon.h>

namespace footfall::bench {

BulletScene::BulletScene(const level::MeshData& mesh)
    : indices_(mesh.indices.begin(), mesh.indices.end()),
      vertices_(mesh.positions.begin(), mesh.positions.end()) {
  btIndexedMesh part;
  part.m_numTriangles = static_cast<int>(mesh.triangle_count());
  part.m_triangleIndexBase = reinterpret_cast<const unsigned char*>(indices_.data());
  part.m_triangleIndexStride = 3 * sizeof(int);
  part.m_numVertices = static_cast<int>(mesh.vertex_count());
  part.m_vertexBase = reinterpret_cast<const unsigned char*>(vertices_.data());
  part.m_vertexStride = 3 * sizeof(float);
  part.m_indexType = PHY_INTEGER;
  part.m_vertexType = PHY_FLOAT;
  arrays_ = std::make_unique<btTriangleIndexVertexArray>();
  arrays_->addIndexedMesh(part, PHY_INTEGER);
  shape_ = std::make_unique<btBvhTriangleMeshShape>(arrays_.get(),
                                                    /*useQuantizedAabbCompression=*/true);
  object_ = std::make_unique<btCollisionObject>();
  object_->setCollisionShape(shape_.get());
  configuration_ = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher_ = std::make_unique<btCollisionDispatcher>(configuration_.get());
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  world_ = std::make_unique<btCollisionWorld>(dispatcher_.get(), broadphase_.get(),
                                              configuration_.get());
  world_->addCollisionObject(object_.get());
  world_->updateAabbs();
}

BulletScene::~BulletScene() {
  if (world_) world_->removeCollisionObject(object_.get());
}

uint64_t BulletScene::RayTest(std::span<const core::GroundRay> rays) {
  uint64_t hits = 0;
  for (const core::GroundRay& ray : rays) {
    const glm::vec3 end = ray.origin + ray.direction * ray.max_distance_m;
    const btVector3 from(ray.origin.x, ray.origin.y, ray.origin.z);
    const btVector3 to(end.x, end.y, end.z);
    btCollisionWorld::ClosestRayResultCallback callback(from, to);
    world_->rayTest(from, to, callback);
    hits += callback.hasHit();
  }
  return hits;
}

}  // namespace footfall::bench
