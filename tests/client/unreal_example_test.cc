// client/examples/unreal_anim_instance: the steps of an Unreal AnimInstance, in Unreal's units
// (cm) and axes (Z up, X forward, Y right), against a real server: feet on the floor and on a
// step, the animation as it is while the server is away, and back after it restarts.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "client/examples/unreal_anim_instance.h"
#include "footfall/client.h"
#include "tests/client/server_process.h"

namespace footfall::testing {
namespace {

using unreal_example::FAnimatedFeet;
using unreal_example::UFootfallAnimInstance;

// A 40 m floor at Z = 0 and a 30 cm step from X 200..400 cm, in Unreal's frame (cm, Z up).
Status UploadLevel(Client& client) {
  UploadLevelRequest request;
  request.level_id = "unreal";
  Mesh& floor = request.meshes.emplace_back();
  floor.name = "floor";
  floor.positions = {-2000, -2000, 0, 2000, -2000, 0, 2000, 2000, 0, -2000, 2000, 0};
  floor.indices = {0, 1, 2, 0, 2, 3};
  Mesh& step = request.meshes.emplace_back();
  step.name = "step_top";
  step.positions = {200, -100, 30, 400, -100, 30, 400, 100, 30, 200, 100, 30};
  step.indices = {0, 1, 2, 0, 2, 3};
  return client.UploadLevel(request, EngineFrame::kUnreal).status();
}

// A character standing at (x, 0) cm on ground at `ground_cm`, facing +X, ankles 10 cm above
// the ground (2 cm too high), balls 12 cm ahead and 5 cm above the ground.
FAnimatedFeet Standing(double x_cm, double ground_cm) {
  FAnimatedFeet f;
  f.ActorLocation = {x_cm, 0, ground_cm};
  f.FootL = {x_cm, -10, ground_cm + 10};
  f.FootR = {x_cm, 10, ground_cm + 10};
  f.BallL = {x_cm + 12, -10, ground_cm + 5};
  f.BallR = {x_cm + 12, 10, ground_cm + 5};
  f.ContactL = f.ContactR = 1.0f;
  return f;
}

// Runs the instance at 60 Hz until `done` or 5 s.
template <typename Done>
bool RunUntil(UFootfallAnimInstance& anim, const FAnimatedFeet& feet, Done done) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < deadline) {
    anim.NativeUpdateAnimation(1.0f / 60.0f, feet);
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

TEST(UnrealExample, AnimInstancePlantsFeetInCentimetersZUpAndFadesWhileTheServerIsAway) {
  ServerProcess server;
  ASSERT_FALSE(server.address().empty()) << server.log();
  auto client = Client::Connect(server.address());
  ASSERT_TRUE(client.ok()) << client.status().message();
  ASSERT_TRUE(UploadLevel(**client).ok());

  UFootfallAnimInstance anim;
  anim.ServerAddress = server.address();
  ASSERT_TRUE(anim.NativeInitializeAnimation()) << anim.LastError;

  // On the floor: the ankle goes to 8 cm (foot height) above Z = 0, X and Y stay.
  ASSERT_TRUE(RunUntil(anim, Standing(0, 0), [&] { return anim.LeftFootAlpha > 0.9f; }));
  EXPECT_NEAR(anim.LeftFootEffector.Z, 8.0, 1.0);
  EXPECT_NEAR(anim.LeftFootEffector.Y, -10.0, 1.0);  // left stays left (Y right)
  EXPECT_NEAR(anim.RightFootEffector.Y, 10.0, 1.0);
  EXPECT_NEAR(anim.LeftFootEffector.X, 0.0, 2.0);
  EXPECT_TRUE(anim.Connected);

  // On the 30 cm step (a new character there).
  anim.CharacterId = 2;
  ASSERT_TRUE(RunUntil(anim, Standing(300, 30), [&] {
    return anim.LeftFootAlpha > 0.9f && anim.LeftFootEffector.Z > 30.0;
  }));
  EXPECT_NEAR(anim.LeftFootEffector.Z, 38.0, 1.0);

  // Away: alpha falls to 0 (the animation as it is); never blocks.
  server.Kill();
  ASSERT_TRUE(RunUntil(anim, Standing(300, 30), [&] { return anim.LeftFootAlpha == 0.0f; }));
  EXPECT_FALSE(anim.Connected);

  // Back (a restarted server has no levels: upload again), and the feet are planted again.
  ASSERT_TRUE(server.Restart()) << server.log();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!UploadLevel(**client).ok() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(RunUntil(anim, Standing(300, 30), [&] { return anim.LeftFootAlpha > 0.9f; }));
  EXPECT_NEAR(anim.LeftFootEffector.Z, 38.0, 1.0);
}

}  // namespace
}  // namespace footfall::testing
