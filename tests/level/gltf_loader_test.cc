// LoadGltf: the real jungle scene checked against an independent walk of its JSON, small .gltf and
// .glb files written by the tests for every supported feature, and one test per malformed input,
// each checking the code and that the message names the file and the accessor or chunk.
#include "server/level/gltf_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_data.h"

namespace footfall::level {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr int kUnsignedByte = 5121;
constexpr int kUnsignedShort = 5123;
constexpr int kUnsignedInt = 5125;
constexpr int kFloat = 5126;

const LoadLimits kLimits;

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ =
        fs::temp_directory_path() / ("footfall_gltf_" + std::string(info->test_suite_name()) + "_" +
                                     info->name() + "_" + std::to_string(std::random_device{}()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void WriteFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Base64(const std::string& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t n = uint8_t(bytes[i]) << 16 | uint8_t(bytes[i + 1]) << 8 | uint8_t(bytes[i + 2]);
    for (int shift : {18, 12, 6, 0}) out += kAlphabet[(n >> shift) & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t n = uint8_t(bytes[i]) << 16;
    out += std::string{kAlphabet[n >> 18], kAlphabet[(n >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const uint32_t n = uint8_t(bytes[i]) << 16 | uint8_t(bytes[i + 1]) << 8;
    out +=
        std::string{kAlphabet[n >> 18], kAlphabet[(n >> 12) & 63], kAlphabet[(n >> 6) & 63], '='};
  }
  return out;
}

template <typename T>
std::string Bytes(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// Builds a glTF document with one binary buffer; writes it as .gltf (external .bin or data URI)
// or as .glb.
class GltfBuilder {
 public:
  GltfBuilder() {
    doc_ = {{"asset", {{"version", "2.0"}}},
            {"scene", 0},
            {"scenes", {{{"nodes", json::array()}}}},
            {"nodes", json::array()},
            {"meshes", json::array()},
            {"accessors", json::array()},
            {"bufferViews", json::array()}};
  }

  // Appends `bytes` (4-byte aligned) as a new bufferView.
  int AddView(const std::string& bytes, size_t byte_stride = 0) {
    while (bin_.size() % 4 != 0) bin_.push_back('\0');
    json view = {{"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", bytes.size()}};
    if (byte_stride != 0) view["byteStride"] = byte_stride;
    bin_ += bytes;
    doc_["bufferViews"].push_back(view);
    return static_cast<int>(doc_["bufferViews"].size() - 1);
  }

  int AddAccessor(int view, int component_type, size_t count, const std::string& type,
                  size_t byte_offset = 0) {
    json accessor = {{"componentType", component_type}, {"count", count}, {"type", type}};
    if (view >= 0) accessor["bufferView"] = view;
    if (byte_offset != 0) accessor["byteOffset"] = byte_offset;
    doc_["accessors"].push_back(accessor);
    return static_cast<int>(doc_["accessors"].size() - 1);
  }

  int AddPositions(const std::vector<float>& xyz) {
    return AddAccessor(AddView(Bytes(xyz)), kFloat, xyz.size() / 3, "VEC3");
  }

  template <typename T>
  int AddIndices(const std::vector<T>& indices, int component_type) {
    return AddAccessor(AddView(Bytes(indices)), component_type, indices.size(), "SCALAR");
  }

  int AddMesh(const json& primitives, const std::string& name = "") {
    json mesh = {{"primitives", primitives}};
    if (!name.empty()) mesh["name"] = name;
    doc_["meshes"].push_back(mesh);
    return static_cast<int>(doc_["meshes"].size() - 1);
  }

  int AddNode(const json& node, bool root = true) {
    doc_["nodes"].push_back(node);
    const int index = static_cast<int>(doc_["nodes"].size() - 1);
    if (root) doc_["scenes"][0]["nodes"].push_back(index);
    return index;
  }

  json& doc() { return doc_; }
  std::string& bin() { return bin_; }

  fs::path WriteGltf(const fs::path& dir, const std::string& name = "level.gltf") {
    WriteFile(dir / "level.bin", bin_);
    json doc = doc_;
    doc["buffers"] = {{{"byteLength", bin_.size()}, {"uri", "level.bin"}}};
    WriteFile(dir / name, doc.dump());
    return dir / name;
  }

  fs::path WriteGltfDataUri(const fs::path& dir) {
    json doc = doc_;
    doc["buffers"] = {{{"byteLength", bin_.size()},
                       {"uri", "data:application/octet-stream;base64," + Base64(bin_)}}};
    WriteFile(dir / "embedded.gltf", doc.dump());
    return dir / "embedded.gltf";
  }

  std::string GlbBytes() const {
    json doc = doc_;
    doc["buffers"] = {{{"byteLength", bin_.size()}}};
    std::string text = doc.dump();
    while (text.size() % 4 != 0) text.push_back(' ');
    std::string bin = bin_;
    while (bin.size() % 4 != 0) bin.push_back('\0');
    std::string glb;
    auto put32 = [&glb](uint32_t v) {
      for (int i = 0; i < 4; ++i) glb.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
    };
    put32(0x46546C67);
    put32(2);
    put32(static_cast<uint32_t>(12 + 8 + text.size() + 8 + bin.size()));
    put32(static_cast<uint32_t>(text.size()));
    put32(0x4E4F534A);
    glb += text;
    put32(static_cast<uint32_t>(bin.size()));
    put32(0x004E4942);
    glb += bin;
    return glb;
  }

  fs::path WriteGlb(const fs::path& dir) {
    WriteFile(dir / "level.glb", GlbBytes());
    return dir / "level.glb";
  }

 private:
  json doc_;
  std::string bin_;
};

// One triangle in the XZ plane whose front (counter-clockwise) face looks up +Y.
const std::vector<float> kTriangle = {0, 0, 0, 0, 0, 1, 1, 0, 0};

GltfBuilder OneTriangle() {
  GltfBuilder b;
  const int positions = b.AddPositions(kTriangle);
  b.AddNode({{"mesh", b.AddMesh({{{"attributes", {{"POSITION", positions}}}}})}});
  return b;
}

MeshData LoadOk(const fs::path& path, const LoadLimits& limits = kLimits) {
  auto result = LoadGltf(path, path.filename().string(), limits);
  EXPECT_TRUE(result.ok()) << result.status().message();
  return result.ok() ? std::move(result).value() : MeshData{};
}

core::Status LoadError(const fs::path& path, const LoadLimits& limits = kLimits) {
  auto result = LoadGltf(path, path.filename().string(), limits);
  EXPECT_FALSE(result.ok()) << "loaded a malformed file";
  return result.ok() ? core::Status::Ok() : result.status();
}

glm::vec3 Vertex(const MeshData& mesh, size_t i) {
  return {mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2]};
}

glm::vec3 TriangleNormal(const MeshData& mesh, size_t t) {
  const glm::vec3 a = Vertex(mesh, mesh.indices[3 * t]);
  const glm::vec3 b = Vertex(mesh, mesh.indices[3 * t + 1]);
  const glm::vec3 c = Vertex(mesh, mesh.indices[3 * t + 2]);
  return glm::normalize(glm::cross(b - a, c - a));
}

void ExpectNear(const glm::vec3& actual, const glm::vec3& expected) {
  EXPECT_NEAR(actual.x, expected.x, 1e-5);
  EXPECT_NEAR(actual.y, expected.y, 1e-5);
  EXPECT_NEAR(actual.z, expected.z, 1e-5);
}

// ---- The real level: independent walk of the JSON with nlohmann::json and GLM ----------------

struct IndependentScene {
  size_t triangles = 0;
  glm::dvec3 lo{std::numeric_limits<double>::max()};
  glm::dvec3 hi{-std::numeric_limits<double>::max()};
  std::vector<std::string> first_names;  // node, mesh, material of the first primitive
};

glm::dmat4 NodeMatrix(const json& node) {
  if (node.contains("matrix")) {
    std::array<double, 16> m{};
    for (int i = 0; i < 16; ++i) m[i] = node["matrix"][i].get<double>();
    return glm::make_mat4(m.data());  // column-major, as glTF stores it
  }
  glm::dmat4 t(1.0), r(1.0), s(1.0);
  if (node.contains("translation")) {
    const auto& v = node["translation"];
    t = glm::translate(t, glm::dvec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()));
  }
  if (node.contains("rotation")) {
    const auto& v = node["rotation"];
    glm::dquat q;
    q.x = v[0].get<double>();
    q.y = v[1].get<double>();
    q.z = v[2].get<double>();
    q.w = v[3].get<double>();
    r = glm::mat4_cast(glm::normalize(q));
  }
  if (node.contains("scale")) {
    const auto& v = node["scale"];
    s = glm::scale(s, glm::dvec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()));
  }
  return t * r * s;
}

void WalkJungle(const json& doc, const std::string& bin, int index, const glm::dmat4& parent,
                IndependentScene* scene) {
  const json& node = doc["nodes"][index];
  const glm::dmat4 world = parent * NodeMatrix(node);
  if (node.contains("mesh")) {
    const json& mesh = doc["meshes"][node["mesh"].get<int>()];
    for (const json& primitive : mesh["primitives"]) {
      if (primitive.value("mode", 4) != 4) continue;
      const json& position = doc["accessors"][primitive["attributes"]["POSITION"].get<int>()];
      const size_t count = position["count"];
      scene->triangles +=
          (primitive.contains("indices")
               ? doc["accessors"][primitive["indices"].get<int>()]["count"].get<size_t>()
               : count) /
          3;
      const json& view = doc["bufferViews"][position["bufferView"].get<int>()];
      const size_t stride = view.value("byteStride", size_t{12});
      const size_t start =
          view.value("byteOffset", size_t{0}) + position.value("byteOffset", size_t{0});
      for (size_t i = 0; i < count; ++i) {
        float xyz[3];
        std::memcpy(xyz, bin.data() + start + i * stride, sizeof xyz);
        const glm::dvec3 p = glm::dvec3(world * glm::dvec4(xyz[0], xyz[1], xyz[2], 1.0));
        scene->lo = glm::min(scene->lo, p);
        scene->hi = glm::max(scene->hi, p);
      }
      if (scene->first_names.empty()) {
        for (const std::string& name :
             {node.value("name", std::string()), mesh.value("name", std::string()),
              primitive.contains("material")
                  ? doc["materials"][primitive["material"].get<int>()].value("name", std::string())
                  : std::string()}) {
          if (!name.empty()) scene->first_names.push_back(name);
        }
      }
    }
  }
  for (const json& child : node.value("children", json::array())) {
    WalkJungle(doc, bin, child.get<int>(), world, scene);
  }
}

TEST(GltfLoaderRealFile, JungleSceneHas18515TrianglesAndIgnoresItsMissingTextures) {
  FOOTFALL_REQUIRE_DATA("levels/jungle/scene.gltf");
  auto mesh = LoadGltf(testing::DataPath("levels/jungle/scene.gltf"), "jungle", kLimits);
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  EXPECT_EQ(mesh->triangle_count(), 18515u);
}

TEST(GltfLoaderRealFile, JungleBoundsMatchAnIndependentWalkOfItsNodesAndBuffer) {
  FOOTFALL_REQUIRE_DATA("levels/jungle/scene.gltf");
  const json doc = json::parse(ReadFile(testing::DataPath("levels/jungle/scene.gltf")));
  const std::string bin = ReadFile(testing::DataPath("levels/jungle/scene.bin"));
  IndependentScene expected;
  for (const json& root : doc["scenes"][doc.value("scene", 0)]["nodes"]) {
    WalkJungle(doc, bin, root.get<int>(), glm::dmat4(1.0), &expected);
  }
  ASSERT_EQ(expected.triangles, 18515u);

  auto mesh = LoadGltf(testing::DataPath("levels/jungle/scene.gltf"), "jungle", kLimits);
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  glm::dvec3 lo(std::numeric_limits<double>::max());
  glm::dvec3 hi(-std::numeric_limits<double>::max());
  for (size_t i = 0; i < mesh->vertex_count(); ++i) {
    lo = glm::min(lo, glm::dvec3(Vertex(*mesh, i)));
    hi = glm::max(hi, glm::dvec3(Vertex(*mesh, i)));
  }
  std::cout << "jungle bounds (m): [" << lo.x << ", " << lo.y << ", " << lo.z << "] .. [" << hi.x
            << ", " << hi.y << ", " << hi.z << "]\n";
  for (int axis = 0; axis < 3; ++axis) {
    const double tolerance = 1e-5 * std::max(1.0, expected.hi[axis] - expected.lo[axis]);
    EXPECT_NEAR(lo[axis], expected.lo[axis], tolerance) << "axis " << axis;
    EXPECT_NEAR(hi[axis], expected.hi[axis], tolerance) << "axis " << axis;
  }
}

TEST(GltfLoaderRealFile, JungleGroupsCoverEveryTriangleAndCarryNodeMeshAndMaterialNames) {
  FOOTFALL_REQUIRE_DATA("levels/jungle/scene.gltf");
  const json doc = json::parse(ReadFile(testing::DataPath("levels/jungle/scene.gltf")));
  const std::string bin = ReadFile(testing::DataPath("levels/jungle/scene.bin"));
  IndependentScene expected;
  for (const json& root : doc["scenes"][doc.value("scene", 0)]["nodes"]) {
    WalkJungle(doc, bin, root.get<int>(), glm::dmat4(1.0), &expected);
  }

  auto mesh = LoadGltf(testing::DataPath("levels/jungle/scene.gltf"), "jungle", kLimits);
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  ASSERT_FALSE(mesh->groups.empty());
  uint32_t next = 0;
  for (const MeshGroup& group : mesh->groups) {
    EXPECT_EQ(group.first_triangle, next);
    EXPECT_GT(group.triangle_count, 0u);
    EXPECT_FALSE(group.names.empty());
    next += group.triangle_count;
  }
  EXPECT_EQ(next, mesh->triangle_count());
  EXPECT_EQ(mesh->groups[0].names, expected.first_names);
  std::cout << mesh->groups.size() << " groups; the first three:\n";
  for (size_t g = 0; g < std::min<size_t>(3, mesh->groups.size()); ++g) {
    std::cout << "  " << mesh->groups[g].triangle_count << " triangles:";
    for (const std::string& name : mesh->groups[g].names) std::cout << " [" << name << "]";
    std::cout << "\n";
  }
}

// ---- glTF written by the tests ---------------------------------------------------------------

// parent = T(10,0,0) * R(+90 deg about +Y: x' = z, z' = -x) * S(2,3,4); child = T(1,1,0).
//   corner (0,0,1) -child-> (1,1,1) -S-> (2,3,4) -R-> (4,3,-2) -T-> (14,3,-2)
//   corner (0,0,0) -child-> (1,1,0) -S-> (2,3,0) -R-> (0,3,-2) -T-> (10,3,-2)
//   corner (1,0,0) -child-> (2,1,0) -S-> (4,3,0) -R-> (0,3,-4) -T-> (10,3,-4)
TEST(GltfLoader, ChildUnderATranslatedRotatedScaledParentLandsWhereComputed) {
  TempDir dir;
  GltfBuilder b;
  const int positions = b.AddPositions(kTriangle);
  const int mesh = b.AddMesh({{{"attributes", {{"POSITION", positions}}}}});
  const double half = std::sqrt(0.5);
  b.AddNode({{"translation", {10, 0, 0}},
             {"rotation", {0, half, 0, half}},  // x y z w
             {"scale", {2, 3, 4}},
             {"children", {1}}});
  b.AddNode({{"translation", {1, 1, 0}}, {"mesh", mesh}}, /*root=*/false);
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  ASSERT_EQ(out.vertex_count(), 3u);
  ExpectNear(Vertex(out, 0), {10, 3, -2});
  ExpectNear(Vertex(out, 1), {14, 3, -2});
  ExpectNear(Vertex(out, 2), {10, 3, -4});
}

// LoadGltfBytes (what the fuzz target drives) is the same parse as LoadGltf of a file.
TEST(GltfLoaderBytes, GlbAndGltfFromMemoryGiveWhatTheFileGives) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  const MeshData from_file = LoadOk(b.WriteGlb(dir.path()));
  auto from_glb = LoadGltfBytes(b.GlbBytes(), true, dir.path(), "mem.glb", kLimits);
  ASSERT_TRUE(from_glb.ok()) << from_glb.status().message();
  EXPECT_EQ(from_glb->positions, from_file.positions);
  EXPECT_EQ(from_glb->indices, from_file.indices);
  const fs::path gltf = b.WriteGltf(dir.path());  // external level.bin beside it
  auto from_gltf = LoadGltfBytes(ReadFile(gltf), false, dir.path(), "mem.gltf", kLimits);
  ASSERT_TRUE(from_gltf.ok()) << from_gltf.status().message();
  EXPECT_EQ(from_gltf->indices, from_file.indices);
}

TEST(GltfLoaderBytes, RefusesWhatTheFileReaderRefusesFromTheHead) {
  TempDir dir;
  auto not_json = LoadGltfBytes("\x01\x02", false, dir.path(), "mem.gltf", kLimits);
  ASSERT_FALSE(not_json.ok());
  EXPECT_THAT(not_json.status().message(), StartsWith("mem.gltf: not a glTF file"));
  LoadLimits small;
  small.max_file_bytes = 4;
  auto big = LoadGltfBytes(OneTriangle().GlbBytes(), true, dir.path(), "mem.glb", small);
  EXPECT_EQ(big.status().code(), core::StatusCode::kResourceExhausted);
  auto no_dir =
      LoadGltfBytes(OneTriangle().GlbBytes(), true, dir.path() / "absent", "mem.glb", kLimits);
  EXPECT_EQ(no_dir.status().code(), core::StatusCode::kNotFound);
}

TEST(GltfLoader, NodeMatrixIsReadColumnMajor) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  // Translation (5, 6, 7) sits in elements 12..14 of a column-major matrix.
  b.doc()["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 5, 6, 7, 1};
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  ExpectNear(Vertex(out, 0), {5, 6, 7});
  ExpectNear(Vertex(out, 2), {6, 6, 7});
}

TEST(GltfLoader, NonIndexedPrimitiveTakesItsVerticesInOrder) {
  TempDir dir;
  const MeshData out = LoadOk(OneTriangle().WriteGltf(dir.path()));
  EXPECT_THAT(out.indices, ElementsAre(0, 1, 2));
  EXPECT_THAT(out.positions, ElementsAre(0, 0, 0, 0, 0, 1, 1, 0, 0));
  ExpectNear(TriangleNormal(out, 0), {0, 1, 0});
}

TEST(GltfLoader, UnsignedByteShortAndIntIndicesAllGiveTheSameTriangles) {
  TempDir dir;
  GltfBuilder b;
  const int positions = b.AddPositions({0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 1});
  const int ubyte = b.AddIndices(std::vector<uint8_t>{0, 2, 1, 0, 3, 2}, kUnsignedByte);
  const int ushort = b.AddIndices(std::vector<uint16_t>{0, 2, 1, 0, 3, 2}, kUnsignedShort);
  const int uint = b.AddIndices(std::vector<uint32_t>{0, 2, 1, 0, 3, 2}, kUnsignedInt);
  json primitives = json::array();
  for (int indices : {ubyte, ushort, uint}) {
    primitives.push_back({{"attributes", {{"POSITION", positions}}}, {"indices", indices}});
  }
  b.AddNode({{"mesh", b.AddMesh(primitives)}});
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  ASSERT_EQ(out.triangle_count(), 6u);
  EXPECT_THAT(out.indices, ElementsAre(0, 2, 1, 0, 3, 2, 4, 6, 5, 4, 7, 6, 8, 10, 9, 8, 11, 10));
}

TEST(GltfLoader, InterleavedPositionsAreReadThroughByteStride) {
  TempDir dir;
  GltfBuilder b;
  // position xyz + normal xyz per vertex: stride 24 bytes.
  const std::vector<float> interleaved = {0, 0, 0, 9, 9, 9, 0, 0, 1, 9, 9, 9, 1, 0, 0, 9, 9, 9};
  const int view = b.AddView(Bytes(interleaved), 24);
  const int positions = b.AddAccessor(view, kFloat, 3, "VEC3");
  const int normals = b.AddAccessor(view, kFloat, 3, "VEC3", 12);
  b.AddNode(
      {{"mesh", b.AddMesh({{{"attributes", {{"POSITION", positions}, {"NORMAL", normals}}}}})}});
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  EXPECT_THAT(out.positions, ElementsAre(0, 0, 0, 0, 0, 1, 1, 0, 0));
}

TEST(GltfLoader, BufferViewAndAccessorByteOffsetsAreBothHonoured) {
  TempDir dir;
  GltfBuilder b;
  b.AddView(std::string(16, '\x7f'));  // padding view so the next one starts at byte 16
  const std::vector<float> data = {-1, -1, -1, 0, 0, 0, 0, 0, 1, 1, 0, 0};
  const int positions = b.AddAccessor(b.AddView(Bytes(data)), kFloat, 3, "VEC3", 12);
  b.AddNode({{"mesh", b.AddMesh({{{"attributes", {{"POSITION", positions}}}}})}});
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  EXPECT_THAT(out.positions, ElementsAre(0, 0, 0, 0, 0, 1, 1, 0, 0));
}

TEST(GltfLoader, EmbeddedDataUriBufferLoads) {
  TempDir dir;
  const MeshData out = LoadOk(OneTriangle().WriteGltfDataUri(dir.path()));
  EXPECT_EQ(out.triangle_count(), 1u);
}

TEST(GltfLoader, BinaryGlbWithABinChunkLoads) {
  TempDir dir;
  const MeshData out = LoadOk(OneTriangle().WriteGlb(dir.path()));
  EXPECT_THAT(out.positions, ElementsAre(0, 0, 0, 0, 0, 1, 1, 0, 0));
}

TEST(GltfLoader, MissingTextureImageIsIgnored) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.doc()["images"] = {{{"uri", "textures/missing.png"}}};
  b.doc()["textures"] = {{{"source", 0}}};
  b.doc()["materials"] = {
      {{"name", "grass"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  b.doc()["meshes"][0]["primitives"][0]["material"] = 0;
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  EXPECT_EQ(out.triangle_count(), 1u);
}

TEST(GltfLoader, PresentTextureImageIsNeverDecoded) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  WriteFile(dir.path() / "not_really.png", "this is not a PNG");
  b.doc()["images"] = {{{"uri", "not_really.png"}}};
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  EXPECT_EQ(out.triangle_count(), 1u);
}

TEST(GltfLoader, GroupNamesAreNodeMeshAndMaterialNames) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.doc()["nodes"][0]["name"] = "stairs_node";
  b.doc()["meshes"][0]["name"] = "stairs_mesh";
  b.doc()["materials"] = {{{"name", "stone"}}};
  b.doc()["meshes"][0]["primitives"][0]["material"] = 0;
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  ASSERT_EQ(out.groups.size(), 1u);
  EXPECT_THAT(out.groups[0].names, ElementsAre("stairs_node", "stairs_mesh", "stone"));
  EXPECT_EQ(out.groups[0].triangle_count, 1u);
}

TEST(GltfLoader, OnlyTheDefaultSceneIsLoaded) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.AddNode({{"mesh", 0}, {"translation", {0, 5, 0}}}, /*root=*/false);
  b.doc()["scenes"].push_back({{"nodes", {1}}});
  b.doc()["scene"] = 1;
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  ASSERT_EQ(out.vertex_count(), 3u);
  EXPECT_FLOAT_EQ(Vertex(out, 0).y, 5.0f);
}

TEST(GltfLoader, EverySceneIsLoadedWhenNoneIsTheDefault) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.AddNode({{"mesh", 0}, {"translation", {0, 5, 0}}}, /*root=*/false);
  b.doc()["scenes"].push_back({{"nodes", {1}}});
  b.doc().erase("scene");
  EXPECT_EQ(LoadOk(b.WriteGltf(dir.path())).triangle_count(), 2u);
}

TEST(GltfLoader, TriangleStripAndFanAreTriangulated) {
  TempDir dir;
  GltfBuilder b;
  const int positions = b.AddPositions({0, 0, 0, 0, 0, 1, 1, 0, 0, 1, 0, 1});
  b.AddNode({{"mesh", b.AddMesh({{{"attributes", {{"POSITION", positions}}}, {"mode", 5}},
                                 {{"attributes", {{"POSITION", positions}}}, {"mode", 6}}})}});
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  // strip 0 1 2 3: (0 1 2), (2 1 3); fan 0 1 2 3: (1 2 0), (2 3 0); offset 4 for the second copy.
  EXPECT_THAT(out.indices, ElementsAre(0, 1, 2, 2, 1, 3, 5, 6, 4, 6, 7, 4));
}

TEST(GltfLoader, PointAndLinePrimitivesAreSkipped) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.doc()["meshes"][0]["primitives"].push_back({{"attributes", {{"POSITION", 0}}}, {"mode", 1}});
  EXPECT_EQ(LoadOk(b.WriteGltf(dir.path())).triangle_count(), 1u);
}

TEST(GltfLoader, MirroringNodeKeepsTheFrontFaceCounterClockwise) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.doc()["nodes"][0]["scale"] = {-1, 1, 1};
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  ExpectNear(TriangleNormal(out, 0), {0, 1, 0});
}

TEST(GltfLoader, SparsePositionsReplaceTheirElements) {
  TempDir dir;
  GltfBuilder b;
  const int positions = b.AddPositions({0, 0, 0, 0, 0, 1, 7, 7, 7});
  const int sparse_indices = b.AddView(Bytes(std::vector<uint16_t>{2, 0}));
  const int sparse_values = b.AddView(Bytes(std::vector<float>{1, 0, 0}));
  b.doc()["accessors"][positions]["sparse"] = {
      {"count", 1},
      {"indices", {{"bufferView", sparse_indices}, {"componentType", kUnsignedShort}}},
      {"values", {{"bufferView", sparse_values}}}};
  b.AddNode({{"mesh", b.AddMesh({{{"attributes", {{"POSITION", positions}}}}})}});
  const MeshData out = LoadOk(b.WriteGltf(dir.path()));
  EXPECT_THAT(out.positions, ElementsAre(0, 0, 0, 0, 0, 1, 1, 0, 0));
}

// ---- Malformed glTF and GLB: one case per test -----------------------------------------------

TEST(GltfLoaderMalformed, GlbHeaderClaiming2GBIsRefusedBeforeAnyAllocation) {
  TempDir dir;
  std::string glb = OneTriangle().GlbBytes();
  const uint32_t two_gb = 0x80000000u;
  std::memcpy(glb.data() + 8, &two_gb, 4);
  WriteFile(dir.path() / "huge.glb", glb);
  const core::Status status = LoadError(dir.path() / "huge.glb");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("huge.glb: GLB header claims 2147483648 bytes"));
}

TEST(GltfLoaderMalformed, GlbChunkClaiming2GBIsRefused) {
  TempDir dir;
  std::string glb = OneTriangle().GlbBytes();
  const uint32_t two_gb = 0x80000000u;
  std::memcpy(glb.data() + 12, &two_gb, 4);  // the JSON chunk's length
  WriteFile(dir.path() / "chunk.glb", glb);
  const core::Status status = LoadError(dir.path() / "chunk.glb");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("chunk.glb: GLB chunk 0 claims 2147483648 bytes"));
}

TEST(GltfLoaderMalformed, TruncatedGlbIsRefused) {
  TempDir dir;
  const std::string glb = OneTriangle().GlbBytes();
  WriteFile(dir.path() / "cut.glb", glb.substr(0, glb.size() / 2));
  const core::Status status = LoadError(dir.path() / "cut.glb");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("cut.glb: GLB header claims"));
}

TEST(GltfLoaderMalformed, TruncatedGltfJsonIsRefused) {
  TempDir dir;
  const fs::path path = OneTriangle().WriteGltf(dir.path(), "cut.gltf");
  const std::string text = ReadFile(path);
  WriteFile(path, text.substr(0, text.size() / 2));
  const core::Status status = LoadError(path);
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("cut.gltf: "));
}

TEST(GltfLoaderMalformed, AccessorBeyondItsBufferViewIsRefusedNamingTheAccessor) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.doc()["accessors"][0]["count"] = 4;  // the view holds 3 vertices (36 bytes)
  const core::Status status = LoadError(b.WriteGltf(dir.path(), "bad.gltf"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(),
            "bad.gltf: accessor 0 needs bytes [0, 48) of bufferView 0, which has 36 bytes");
}

TEST(GltfLoaderMalformed, BufferViewBeyondItsBufferIsRefusedNamingTheAccessor) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.doc()["bufferViews"][0]["byteOffset"] = 4;  // [4, 40) of a 36-byte buffer
  const core::Status status = LoadError(b.WriteGltf(dir.path(), "bad.gltf"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(),
            "bad.gltf: accessor 0: bufferView 0 spans bytes [4, 40) of buffer 0, which has 36 "
            "bytes");
}

TEST(GltfLoaderMalformed, IndexBeyondTheVertexCountIsRefusedNamingTheAccessor) {
  TempDir dir;
  GltfBuilder b;
  const int positions = b.AddPositions(kTriangle);
  const int indices = b.AddIndices(std::vector<uint32_t>{0, 1, 70000}, kUnsignedInt);
  b.AddNode(
      {{"mesh", b.AddMesh({{{"attributes", {{"POSITION", positions}}}, {"indices", indices}}})}});
  const core::Status status = LoadError(b.WriteGltf(dir.path(), "bad.gltf"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "bad.gltf: accessor 1: index 70000 is beyond 3 vertices");
}

TEST(GltfLoaderMalformed, NanPositionIsRefusedNamingTheAccessor) {
  TempDir dir;
  GltfBuilder b;
  const int positions = b.AddPositions({0, 0, 0, 0, std::nanf(""), 1, 1, 0, 0});
  b.AddNode({{"mesh", b.AddMesh({{{"attributes", {{"POSITION", positions}}}}})}});
  const core::Status status = LoadError(b.WriteGltf(dir.path(), "bad.gltf"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "bad.gltf: accessor 0: position 1 is NaN");
}

TEST(GltfLoaderMalformed, InfPositionIsRefusedNamingTheAccessor) {
  TempDir dir;
  GltfBuilder b;
  const float inf = std::numeric_limits<float>::infinity();
  const int positions = b.AddPositions({0, 0, 0, 0, 0, 1, 1, 0, -inf});
  b.AddNode({{"mesh", b.AddMesh({{{"attributes", {{"POSITION", positions}}}}})}});
  const core::Status status = LoadError(b.WriteGltf(dir.path(), "bad.gltf"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "bad.gltf: accessor 0: position 2 is Inf");
}

TEST(GltfLoaderMalformed, PositionThatIsNotFloatVec3IsRefused) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.doc()["accessors"][0]["type"] = "VEC2";
  const core::Status status = LoadError(b.WriteGltf(dir.path(), "bad.gltf"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.gltf: accessor 0: expected a FLOAT VEC3"));
}

TEST(GltfLoaderMalformed, MissingExternalBufferFileIsRefusedNamingIt) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  const fs::path path = b.WriteGltf(dir.path(), "bad.gltf");
  fs::remove(dir.path() / "level.bin");
  const core::Status status = LoadError(path);
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.gltf: "));
  EXPECT_THAT(status.message(), HasSubstr("level.bin"));
}

TEST(GltfLoaderMalformed, ExternalBufferOutsideTheGltfFolderIsRefused) {
  TempDir dir;
  fs::create_directories(dir.path() / "level");
  GltfBuilder b = OneTriangle();
  b.WriteGltf(dir.path());  // level.bin next to, not inside, level/
  json doc = b.doc();
  doc["buffers"] = {{{"byteLength", b.bin().size()}, {"uri", "../level.bin"}}};
  WriteFile(dir.path() / "level" / "escape.gltf", doc.dump());
  const core::Status status = LoadError(dir.path() / "level" / "escape.gltf");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("escape.gltf: "));
  EXPECT_THAT(status.message(), HasSubstr("outside the glTF's folder"));
}

TEST(GltfLoaderMalformed, EmptyFileIsRefused) {
  TempDir dir;
  WriteFile(dir.path() / "empty.gltf", "");
  const core::Status status = LoadError(dir.path() / "empty.gltf");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("empty.gltf: "));
}

TEST(GltfLoaderMalformed, BinaryGarbageIsRefused) {
  TempDir dir;
  std::mt19937 random(7);
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage.push_back(static_cast<char>(random() & 0xff));
  WriteFile(dir.path() / "garbage.gltf", garbage);
  const core::Status status = LoadError(dir.path() / "garbage.gltf");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("garbage.gltf: "));
}

TEST(GltfLoaderMalformed, BinaryGarbageNamedGlbIsRefusedAsNotAGlb) {
  TempDir dir;
  WriteFile(dir.path() / "garbage.glb", std::string(64, '\x5a'));
  const core::Status status = LoadError(dir.path() / "garbage.glb");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("garbage.glb: not a GLB file"));
}

TEST(GltfLoaderMalformed, NodeCycleIsRefused) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.doc()["nodes"][0]["children"] = {0};
  const core::Status status = LoadError(b.WriteGltf(dir.path(), "bad.gltf"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.gltf: node 0 is reached twice"));
}

TEST(GltfLoaderMalformed, FileOverTheByteLimitIsResourceExhausted) {
  TempDir dir;
  LoadLimits limits;
  limits.max_file_bytes = 64;
  const core::Status status = LoadError(OneTriangle().WriteGltf(dir.path(), "big.gltf"), limits);
  EXPECT_EQ(status.code(), core::StatusCode::kResourceExhausted);
  EXPECT_THAT(status.message(), StartsWith("big.gltf: "));
}

TEST(GltfLoaderMalformed, MoreTrianglesThanTheLimitIsResourceExhausted) {
  TempDir dir;
  GltfBuilder b = OneTriangle();
  b.AddNode({{"mesh", 0}});
  LoadLimits limits;
  limits.max_triangles = 1;
  const core::Status status = LoadError(b.WriteGltf(dir.path(), "big.gltf"), limits);
  EXPECT_EQ(status.code(), core::StatusCode::kResourceExhausted);
  EXPECT_THAT(status.message(), StartsWith("big.gltf: more than 1 triangles"));
}

}  // namespace
}  // namespace footfall::level
