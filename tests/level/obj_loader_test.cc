// ParseObj: real nav_test.obj, generated OBJ text for every supported form, and one test per
// malformed input, each checking the code and that the message names the file and the line.
#include "server/level/obj_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/test_data.h"

namespace footfall::level {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const LoadLimits kLimits;

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

MeshData ParseOk(const std::string& text, const LoadLimits& limits = kLimits) {
  auto result = ParseObj(text, "test.obj", limits);
  EXPECT_TRUE(result.ok()) << result.status().message();
  return result.ok() ? std::move(result).value() : MeshData{};
}

core::Status ParseError(const std::string& text, const LoadLimits& limits = kLimits) {
  auto result = ParseObj(text, "bad.obj", limits);
  EXPECT_FALSE(result.ok()) << "parsed a malformed file";
  return result.ok() ? core::Status::Ok() : result.status();
}

// A unit square in the XZ plane (4 vertices) followed by `faces`.
std::string Square(const std::string& faces) {
  return "v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\n" + faces;
}

// ---- The real level -------------------------------------------------------------------------

TEST(ObjLoaderRealFile, NavTestHas1612TrianglesAnd884Vertices) {
  FOOTFALL_REQUIRE_DATA("levels/nav_test.obj");
  const std::string text = ReadFile(testing::DataPath("levels/nav_test.obj"));
  auto mesh = ParseObj(text, "nav_test.obj", kLimits);
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  EXPECT_EQ(mesh->triangle_count(), 1612u);
  EXPECT_EQ(mesh->vertex_count(), 884u);
  // Expected runs: the file restates `g ...` / `usemtl Default` before every part, so a new run
  // starts only where the group name differs from the previous part's.
  std::vector<std::pair<std::string, uint32_t>> runs;  // group name, triangles
  std::istringstream lines(text);
  std::string group;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("g ", 0) == 0) group = line.substr(2, line.find_last_not_of(" \r") - 1);
    if (line.rfind("f ", 0) != 0) continue;
    std::istringstream corners(line.substr(2));
    uint32_t n = 0;
    for (std::string corner; corners >> corner;) ++n;
    if (runs.empty() || runs.back().first != group) runs.push_back({group, 0});
    runs.back().second += n - 2;
  }
  ASSERT_EQ(mesh->groups.size(), runs.size());
  uint32_t first = 0;
  for (size_t i = 0; i < runs.size(); ++i) {
    EXPECT_THAT(mesh->groups[i].names, ElementsAre("nav_test.obj", runs[i].first, "Default"));
    EXPECT_EQ(mesh->groups[i].first_triangle, first);
    EXPECT_EQ(mesh->groups[i].triangle_count, runs[i].second);
    first += runs[i].second;
  }
  EXPECT_EQ(first, 1612u);
}

TEST(ObjLoaderRealFile, NavTestBoundsMatchAnIndependentScanOfItsVertexLines) {
  FOOTFALL_REQUIRE_DATA("levels/nav_test.obj");
  const std::string text = ReadFile(testing::DataPath("levels/nav_test.obj"));
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                 std::numeric_limits<float>::max()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  size_t vertex_lines = 0;
  size_t fan_triangles = 0;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    float v[3];
    if (std::sscanf(line.c_str(), "v %f %f %f", &v[0], &v[1], &v[2]) == 3 &&
        line.rfind("v ", 0) == 0) {
      ++vertex_lines;
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], v[i]);
        hi[i] = std::max(hi[i], v[i]);
      }
    } else if (line.rfind("f ", 0) == 0) {
      std::istringstream corners(line.substr(2));
      size_t n = 0;
      for (std::string corner; corners >> corner;) ++n;
      fan_triangles += n - 2;
    }
  }
  ASSERT_EQ(vertex_lines, 884u);
  EXPECT_EQ(fan_triangles, 1612u);

  auto mesh = ParseObj(text, "nav_test.obj", kLimits);
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  for (int axis = 0; axis < 3; ++axis) {
    float mesh_lo = std::numeric_limits<float>::max();
    float mesh_hi = -mesh_lo;
    for (size_t i = axis; i < mesh->positions.size(); i += 3) {
      mesh_lo = std::min(mesh_lo, mesh->positions[i]);
      mesh_hi = std::max(mesh_hi, mesh->positions[i]);
    }
    EXPECT_FLOAT_EQ(mesh_lo, lo[axis]) << "axis " << axis;
    EXPECT_FLOAT_EQ(mesh_hi, hi[axis]) << "axis " << axis;
  }
}

// ---- Generated OBJ ---------------------------------------------------------------------------

TEST(ObjLoader, QuadIsSplitIntoTwoTrianglesFannedFromItsFirstCorner) {
  const MeshData mesh = ParseOk(Square("f 1 2 3 4\n"));
  EXPECT_EQ(mesh.vertex_count(), 4u);
  EXPECT_THAT(mesh.indices, ElementsAre(0, 1, 2, 0, 2, 3));
  EXPECT_THAT(mesh.positions, ElementsAre(0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 1));
}

TEST(ObjLoader, PentagonBecomesThreeTrianglesFannedFromItsFirstCorner) {
  const MeshData mesh = ParseOk("v 0 0 0\nv 2 0 0\nv 3 0 2\nv 1 0 3\nv -1 0 2\nf 1 2 3 4 5\n");
  EXPECT_THAT(mesh.indices, ElementsAre(0, 1, 2, 0, 2, 3, 0, 3, 4));
}

TEST(ObjLoader, NegativeIndicesCountBackFromTheLastVertexDefinedSoFar) {
  // -1 is the newest vertex at the face, not at the end of the file.
  const MeshData mesh = ParseOk(Square("f -4 -3 -2\nv 5 5 5\nf -1 -2 -3\n"));
  EXPECT_THAT(mesh.indices, ElementsAre(0, 1, 2, 4, 3, 2));
}

TEST(ObjLoader, AllFourFaceVertexFormsGiveTheSameTriangles) {
  const std::string uv_normal = "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 1 0\n";
  const char* faces[] = {"f 1 2 3\n", "f 1/1 2/2 3/3\n", "f 1//1 2//1 3//1\n",
                         "f 1/1/1 2/2/1 3/3/1\n", "f -4/-3/-1 -3/-2/-1 -2/-1/-1\n"};
  for (const char* face : faces) {
    SCOPED_TRACE(face);
    const MeshData mesh = ParseOk(Square(uv_normal + face));
    EXPECT_THAT(mesh.indices, ElementsAre(0, 1, 2));
  }
}

TEST(ObjLoader, ObjectGroupAndMaterialNamesAreKeptPerRunOfTriangles) {
  const MeshData mesh =
      ParseOk(Square("o crate\n"
                     "g wood top\n"
                     "usemtl oak\n"
                     "f 1 2 3\n"
                     "f 1 3 4\n"
                     "usemtl steel\n"
                     "f 1 2 3 4\n"
                     "g\n"
                     "o floor\n"
                     "f 1 2 3\n"));
  ASSERT_EQ(mesh.groups.size(), 3u);
  EXPECT_THAT(mesh.groups[0].names, ElementsAre("crate", "wood", "top", "oak"));
  EXPECT_EQ(mesh.groups[0].first_triangle, 0u);
  EXPECT_EQ(mesh.groups[0].triangle_count, 2u);
  EXPECT_THAT(mesh.groups[1].names, ElementsAre("crate", "wood", "top", "steel"));
  EXPECT_EQ(mesh.groups[1].first_triangle, 2u);
  EXPECT_EQ(mesh.groups[1].triangle_count, 2u);
  EXPECT_THAT(mesh.groups[2].names, ElementsAre("floor", "steel"));
  EXPECT_EQ(mesh.groups[2].first_triangle, 4u);
  EXPECT_EQ(mesh.groups[2].triangle_count, 1u);
}

TEST(ObjLoader, TrianglesBeforeAnyNameFormAnUnnamedFirstGroup) {
  const MeshData mesh = ParseOk(Square("f 1 2 3\ng named\nf 1 3 4\n"));
  ASSERT_EQ(mesh.groups.size(), 2u);
  EXPECT_TRUE(mesh.groups[0].names.empty());
  EXPECT_THAT(mesh.groups[1].names, ElementsAre("named"));
  EXPECT_EQ(mesh.groups[1].first_triangle, 1u);
}

TEST(ObjLoader, RestatingTheSameNamesContinuesTheGroup) {
  const MeshData mesh = ParseOk(Square("g a\nf 1 2 3\ng a\nusemtl\nf 1 3 4\n"));
  ASSERT_EQ(mesh.groups.size(), 1u);
  EXPECT_EQ(mesh.groups[0].triangle_count, 2u);
}

TEST(ObjLoader, CrlfTabsAndTrailingWhitespaceAreTolerated) {
  const MeshData mesh =
      ParseOk("v\t0 0 0 \r\n  v 1\t0 0\t\r\nv 1 0 1\r\n\r\ng\tpart \r\nf 1\t2  3 \t\r\n");
  EXPECT_EQ(mesh.vertex_count(), 3u);
  EXPECT_THAT(mesh.indices, ElementsAre(0, 1, 2));
  ASSERT_EQ(mesh.groups.size(), 1u);
  EXPECT_THAT(mesh.groups[0].names, ElementsAre("part"));
}

TEST(ObjLoader, BackslashContinuesAStatementOnTheNextLine) {
  const MeshData mesh = ParseOk(Square("f 1 2 \\\r\n  3 4\n"));
  EXPECT_THAT(mesh.indices, ElementsAre(0, 1, 2, 0, 2, 3));
}

TEST(ObjLoader, ErrorAfterAContinuedLineNamesThePhysicalLine) {
  const core::Status status = ParseError(Square("f 1 2 \\\n 3\nf 1 2 9\n"));
  EXPECT_THAT(status.message(), StartsWith("bad.obj:7: "));
}

TEST(ObjLoader, CommentsAndNonGeometryStatementsAreIgnored) {
  const MeshData mesh = ParseOk(
      "# a comment\n"
      "mtllib level.mtl\n"
      "v 0 0 0\nv 1 0 0\nv 1 0 1 # trailing comment\n"
      "vt 0 0\nvn 0 1 0\nvp 0.5\n"
      "s off\n"
      "l 1 2\n"
      "p 3\n"
      "cstype bspline\n"
      "f 1 2 3 # trailing comment\n");
  EXPECT_EQ(mesh.vertex_count(), 3u);
  EXPECT_EQ(mesh.triangle_count(), 1u);
}

TEST(ObjLoader, VertexWeightAndVertexColoursAfterXyzAreAccepted) {
  const MeshData mesh = ParseOk("v 0 0 0 1\nv 1 0 0 0.5 0.5 0.5\nv +1 0 1e-50\nf 1 2 3\n");
  EXPECT_THAT(mesh.positions, ElementsAre(0, 0, 0, 1, 0, 0, 1, 0, 0));
}

// ---- Malformed OBJ: one case per test --------------------------------------------------------

TEST(ObjLoaderMalformed, TruncatedVertexLineIsRefusedNamingTheLine) {
  const core::Status status = ParseError(Square("f 1 2 3\nv 1.0 2.0"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj:6: "));
  EXPECT_THAT(status.message(), HasSubstr("x y z"));
}

TEST(ObjLoaderMalformed, TruncatedNumberIsRefusedAsABadNumber) {
  const core::Status status = ParseError(Square("f 1 2 3\nv 1.0 2.0 3.5e"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj:6: "));
  EXPECT_THAT(status.message(), HasSubstr("bad number '3.5e'"));
}

TEST(ObjLoaderMalformed, FaceWithTwoVerticesIsRefused) {
  const core::Status status = ParseError(Square("f 1 2\n"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj:5: "));
  EXPECT_THAT(status.message(), HasSubstr("face has 2 vertices"));
}

TEST(ObjLoaderMalformed, IndexBeyondTheVertexCountIsRefusedNamingIndexAndCount) {
  std::string text;
  for (int i = 0; i < 880; ++i) text += "v " + std::to_string(i) + " 0 0\n";
  text += "f 1 2 912\n";
  const core::Status status = ParseError(text);
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "bad.obj:881: vertex index 912 is beyond 880 vertices");
}

TEST(ObjLoaderMalformed, NegativeIndexBeforeTheFirstVertexIsRefused) {
  const core::Status status = ParseError(Square("f -1 -2 -5\n"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "bad.obj:5: vertex index -5 is beyond 4 vertices");
}

TEST(ObjLoaderMalformed, IndexZeroIsRefused) {
  const core::Status status = ParseError(Square("f 0 1 2\n"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj:5: vertex index 0"));
}

TEST(ObjLoaderMalformed, GarbageInAFaceVertexIsRefused) {
  const core::Status status = ParseError(Square("f 1/x 2 3\n"));
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj:5: bad vertex reference '1/x'"));
}

TEST(ObjLoaderMalformed, NanVertexIsRefused) {
  const core::Status status = ParseError("v 0 0 0\nv 1 nan 0\nv 1 0 1\nf 1 2 3\n");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "bad.obj:2: vertex 2 has a NaN y coordinate");
}

TEST(ObjLoaderMalformed, InfVertexIsRefused) {
  const core::Status status = ParseError("v 0 0 0\nv 1 0 0\nv 1 0 -inf\nf 1 2 3\n");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "bad.obj:3: vertex 3 has an Inf z coordinate");
}

TEST(ObjLoaderMalformed, CoordinateBeyondTheFloatRangeIsRefusedAsInf) {
  const core::Status status = ParseError("v 1e39 0 0\n");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj:1: "));
  EXPECT_THAT(status.message(), HasSubstr("beyond the float range"));
}

TEST(ObjLoaderMalformed, EmptyFileIsRefused) {
  const core::Status status = ParseError("");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj: no triangles"));
}

TEST(ObjLoaderMalformed, FileWithVerticesButNoFacesIsRefused) {
  const core::Status status = ParseError("# only points\nv 0 0 0\nv 1 0 0\nv 1 0 1\n");
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj: no triangles"));
}

TEST(ObjLoaderMalformed, BinaryGarbageIsRefusedNamingTheLine) {
  std::mt19937 random(42);
  std::string text = Square("f 1 2 3\n");  // 5 good lines, then random bytes
  for (int i = 0; i < 4096; ++i) text.push_back(static_cast<char>(random() & 0xff));
  const core::Status status = ParseError(text);
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj:"));
  EXPECT_THAT(status.message(), HasSubstr("binary data"));
}

TEST(ObjLoaderMalformed, ControlBytesWithoutNulAreRefusedAsBinary) {
  std::string text = "v 0 0 0\n";
  for (int i = 0; i < 200; ++i) text += "\x01\x02\x03\x1b";
  const core::Status status = ParseError(text);
  EXPECT_EQ(status.code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), StartsWith("bad.obj:2: binary data"));
}

TEST(ObjLoaderMalformed, MoreTrianglesThanTheLimitIsResourceExhausted) {
  LoadLimits limits;
  limits.max_triangles = 1;
  const core::Status status = ParseError(Square("f 1 2 3 4\n"), limits);
  EXPECT_EQ(status.code(), core::StatusCode::kResourceExhausted);
  EXPECT_THAT(status.message(), StartsWith("bad.obj:5: "));
}

}  // namespace
}  // namespace footfall::level
