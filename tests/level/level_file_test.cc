// ResolveAssetPath keeps every request inside the asset root; LoadLevelFile picks the loader by
// extension and enforces the byte limit. Each test gets its own temporary asset root.
#include "server/level/level_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace footfall::level {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

constexpr char kTriangleObj[] = "v 0 0 0\nv 0 0 1\nv 1 0 0\nf 1 2 3\n";

// <tmp>/footfall_assets_<test>_<n>/ holding `assets/` (the root) and `outside/` beside it.
class AssetRootTest : public ::testing::Test {
 protected:
  AssetRootTest() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    base_ = fs::temp_directory_path() / ("footfall_assets_" + std::string(info->name()) + "_" +
                                         std::to_string(std::random_device{}()));
    fs::remove_all(base_);
    root_ = base_ / "assets";
    fs::create_directories(root_ / "levels");
    fs::create_directories(base_ / "outside");
  }
  ~AssetRootTest() override {
    std::error_code ec;
    fs::remove_all(base_, ec);
  }

  static void Write(const fs::path& path, const std::string& text) {
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << text;
  }

  fs::path base_;
  fs::path root_;
};

TEST_F(AssetRootTest, FileInsideTheRootResolvesToItsCanonicalPath) {
  Write(root_ / "levels" / "a.obj", kTriangleObj);
  auto path = ResolveAssetPath(root_, "levels/./a.obj");
  ASSERT_TRUE(path.ok()) << path.status().message();
  EXPECT_EQ(*path, fs::canonical(root_ / "levels" / "a.obj"));
}

TEST_F(AssetRootTest, DotDotThatStaysInsideTheRootIsAllowed) {
  Write(root_ / "a.obj", kTriangleObj);
  EXPECT_TRUE(ResolveAssetPath(root_, "levels/../a.obj").ok());
}

TEST_F(AssetRootTest, ParentDirectoryEscapeIsPermissionDenied) {
  Write(base_ / "x.obj", kTriangleObj);
  auto path = ResolveAssetPath(root_, "../x.obj");
  ASSERT_FALSE(path.ok());
  EXPECT_EQ(path.status().code(), core::StatusCode::kPermissionDenied);
  EXPECT_THAT(path.status().message(), HasSubstr("../x.obj"));
}

TEST_F(AssetRootTest, DotDotDeeperInThePathThatEscapesIsPermissionDenied) {
  auto path = ResolveAssetPath(root_, "levels/../../outside/x.obj");
  EXPECT_EQ(path.status().code(), core::StatusCode::kPermissionDenied);
}

TEST_F(AssetRootTest, AbsolutePathIsPermissionDenied) {
  Write(root_ / "a.obj", kTriangleObj);
  auto path = ResolveAssetPath(root_, (root_ / "a.obj").string());
  ASSERT_FALSE(path.ok());
  EXPECT_EQ(path.status().code(), core::StatusCode::kPermissionDenied);
}

TEST_F(AssetRootTest, EmptyPathIsPermissionDenied) {
  EXPECT_EQ(ResolveAssetPath(root_, "").status().code(), core::StatusCode::kPermissionDenied);
}

TEST_F(AssetRootTest, SymlinkToAFileOutsideTheRootIsPermissionDenied) {
  Write(base_ / "outside" / "secret.obj", kTriangleObj);
  fs::create_symlink(base_ / "outside" / "secret.obj", root_ / "levels" / "link.obj");
  auto path = ResolveAssetPath(root_, "levels/link.obj");
  ASSERT_FALSE(path.ok());
  EXPECT_EQ(path.status().code(), core::StatusCode::kPermissionDenied);
}

TEST_F(AssetRootTest, SymlinkedDirectoryOutsideTheRootIsPermissionDenied) {
  Write(base_ / "outside" / "secret.obj", kTriangleObj);
  fs::create_directory_symlink("../../outside", root_ / "levels" / "out");
  auto path = ResolveAssetPath(root_, "levels/out/secret.obj");
  EXPECT_EQ(path.status().code(), core::StatusCode::kPermissionDenied);
}

TEST_F(AssetRootTest, DanglingSymlinkPointingOutsideIsPermissionDenied) {
  fs::create_symlink(base_ / "outside" / "not_there.obj", root_ / "dangling.obj");
  auto path = ResolveAssetPath(root_, "dangling.obj");
  EXPECT_EQ(path.status().code(), core::StatusCode::kPermissionDenied);
}

TEST_F(AssetRootTest, SymlinkThatStaysInsideTheRootIsAllowed) {
  Write(root_ / "levels" / "real.obj", kTriangleObj);
  fs::create_symlink("levels/real.obj", root_ / "alias.obj");
  auto path = ResolveAssetPath(root_, "alias.obj");
  ASSERT_TRUE(path.ok()) << path.status().message();
  EXPECT_EQ(*path, fs::canonical(root_ / "levels" / "real.obj"));
}

TEST_F(AssetRootTest, SiblingWhoseNameStartsWithTheRootsNameIsPermissionDenied) {
  // <base>/assets2 starts with the string "<base>/assets" but is not inside it.
  Write(base_ / "assets2" / "x.obj", kTriangleObj);
  fs::create_symlink(base_ / "assets2" / "x.obj", root_ / "x.obj");
  auto path = ResolveAssetPath(root_, "x.obj");
  ASSERT_FALSE(path.ok());
  EXPECT_EQ(path.status().code(), core::StatusCode::kPermissionDenied);
}

TEST_F(AssetRootTest, MissingFileIsNotFound) {
  auto path = ResolveAssetPath(root_, "levels/missing.obj");
  ASSERT_FALSE(path.ok());
  EXPECT_EQ(path.status().code(), core::StatusCode::kNotFound);
  EXPECT_THAT(path.status().message(), HasSubstr("levels/missing.obj"));
}

TEST_F(AssetRootTest, RootGivenWithATrailingSlashWorksTheSame) {
  Write(root_ / "a.obj", kTriangleObj);
  EXPECT_TRUE(ResolveAssetPath(root_.string() + "/", "a.obj").ok());
}

TEST_F(AssetRootTest, LoadLevelFileReadsObjWhateverTheCaseOfItsExtension) {
  Write(root_ / "A.OBJ", kTriangleObj);
  auto mesh = LoadLevelFile(root_ / "A.OBJ", "A.OBJ", LoadLimits{});
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  EXPECT_EQ(mesh->triangle_count(), 1u);
}

TEST_F(AssetRootTest, LoadLevelFileReadsGltfWhateverTheCaseOfItsExtension) {
  // One triangle, its buffer in a data URI (36 bytes: 9 floats).
  Write(root_ / "t.GLTF",
        R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
        R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
        R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],)"
        R"("bufferViews":[{"buffer":0,"byteLength":36}],)"
        R"("buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,)"
        R"(AAAAAAAAAAAAAAAAAAAAAAAAAAAAAIA/AACAPwAAAAAAAAAA"}]})");
  auto mesh = LoadLevelFile(root_ / "t.GLTF", "t.GLTF", LoadLimits{});
  ASSERT_TRUE(mesh.ok()) << mesh.status().message();
  EXPECT_EQ(mesh->triangle_count(), 1u);
}

TEST_F(AssetRootTest, LoadLevelFileRefusesAnUnknownExtension) {
  Write(root_ / "level.fbx", kTriangleObj);
  auto mesh = LoadLevelFile(root_ / "level.fbx", "level.fbx", LoadLimits{});
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(mesh.status().message(), StartsWith("level.fbx: unknown level file extension"));
}

TEST_F(AssetRootTest, LoadLevelFileRefusesAFileOverTheByteLimit) {
  Write(root_ / "a.obj", kTriangleObj);
  LoadLimits limits;
  limits.max_file_bytes = 8;
  auto mesh = LoadLevelFile(root_ / "a.obj", "a.obj", limits);
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.status().code(), core::StatusCode::kResourceExhausted);
  EXPECT_THAT(mesh.status().message(), StartsWith("a.obj: "));
}

TEST_F(AssetRootTest, LoadLevelFileOfAMissingFileIsNotFound) {
  auto mesh = LoadLevelFile(root_ / "gone.obj", "gone.obj", LoadLimits{});
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.status().code(), core::StatusCode::kNotFound);
  EXPECT_THAT(mesh.status().message(), StartsWith("gone.obj: "));
}

TEST_F(AssetRootTest, LoadLevelFileNamesTheFileAndLineOfAnObjError) {
  Write(root_ / "bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n");
  auto mesh = LoadLevelFile(root_ / "bad.obj", "levels/bad.obj", LoadLimits{});
  ASSERT_FALSE(mesh.ok());
  EXPECT_EQ(mesh.status().message(), "levels/bad.obj:3: vertex index 3 is beyond 2 vertices");
}

TEST_F(AssetRootTest, APathWithANulIsInvalidArgumentNotItsPrefix) {
  Write(root_ / "a.obj", kTriangleObj);  // what a path cut at the NUL would open
  auto path = ResolveAssetPath(root_, std::string("a.obj\0/../../etc/passwd", 23));
  ASSERT_FALSE(path.ok());
  EXPECT_EQ(path.status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_THAT(path.status().message(), HasSubstr("holds a NUL byte at offset 5"));
}

TEST_F(AssetRootTest, ALongPathIsQuotedShortInItsMessage) {
  const std::string relative = "../" + std::string(100'000, 'a') + ".obj";
  auto path = ResolveAssetPath(root_, relative);
  ASSERT_FALSE(path.ok());
  EXPECT_EQ(path.status().code(), core::StatusCode::kPermissionDenied);
  EXPECT_LT(path.status().message().size(), 200u);
  EXPECT_THAT(path.status().message(), StartsWith("'../aaaa"));
  EXPECT_THAT(path.status().message(), HasSubstr("(99907 more bytes)' leaves the asset root"));
}

// ReadFileBytes gives its check every block as it arrives and stops at the first refusal.
TEST_F(AssetRootTest, ReadFileBytesStopsAtTheFirstBlockItsCheckRefuses) {
  Write(root_ / "big.bin", "");
  fs::resize_file(root_ / "big.bin", 20 << 20);
  std::vector<size_t> blocks;
  const ReadCheck check = [&](std::string_view read, size_t block_begin, uint64_t file_bytes) {
    EXPECT_EQ(file_bytes, 20u << 20);
    blocks.push_back(read.size() - block_begin);
    if (blocks.size() < 2) return core::Status::Ok();
    return core::InvalidArgument("enough " + RefusedAfter(read.size(), file_bytes));
  };
  std::string bytes;
  const core::Status status = ReadFileBytes(root_ / "big.bin", "big.bin", 1 << 30, &bytes, check);
  EXPECT_EQ(status.message(), "enough (refused after reading its first " +
                                  std::to_string(kReadHeadBytes + kReadBlockBytes) +
                                  " of 20971520 bytes)");
  EXPECT_EQ(blocks, (std::vector<size_t>{kReadHeadBytes, kReadBlockBytes}));
}

TEST_F(AssetRootTest, ReadFileBytesWithoutARefusalReadsTheWholeFile) {
  std::string text;
  for (int i = 0; i < 1'000'000; ++i) text += static_cast<char>('a' + i % 26);
  Write(root_ / "text.txt", text);
  size_t calls = 0;
  std::string bytes;
  const core::Status status = ReadFileBytes(root_ / "text.txt", "text.txt", 1 << 30, &bytes,
                                            [&](std::string_view, size_t, uint64_t) {
                                              ++calls;
                                              return core::Status::Ok();
                                            });
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(bytes, text);
  EXPECT_EQ(calls, 2u);  // 64 KiB, then the rest
}

TEST_F(AssetRootTest, LoadLevelFileRefusesAFileOfZerosFromItsFirstBytes) {
  for (const char* name : {"zeros.obj", "zeros.glb", "zeros.gltf"}) {
    Write(root_ / name, "");
    fs::resize_file(root_ / name, 32 << 20);
    auto mesh = LoadLevelFile(root_ / name, name, LoadLimits{});
    ASSERT_FALSE(mesh.ok()) << name;
    EXPECT_EQ(mesh.status().code(), core::StatusCode::kInvalidArgument);
    EXPECT_THAT(mesh.status().message(), StartsWith(name));
    EXPECT_THAT(mesh.status().message(),
                HasSubstr("(refused after reading its first 65536 of 33554432 bytes)"));
  }
}

TEST_F(AssetRootTest, LoadLevelFileAcceptsAGltfThatStartsWithWhitespaceAndAByteOrderMark) {
  Write(root_ / "empty.gltf", "\xEF\xBB\xBF  \n\t{\"asset\": {\"version\": \"2.0\"}}");
  auto mesh = LoadLevelFile(root_ / "empty.gltf", "empty.gltf", LoadLimits{});
  ASSERT_FALSE(mesh.ok());  // valid JSON, no triangles: refused by the loader, not the head check
  EXPECT_THAT(mesh.status().message(), Not(HasSubstr("not a glTF file")));
  EXPECT_THAT(mesh.status().message(), StartsWith("empty.gltf: "));
}

}  // namespace
}  // namespace footfall::level
