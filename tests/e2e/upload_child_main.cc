// footfall-test-upload-child: a client that starts an UploadLevel and never finishes it, for the
// fault tests to kill (SIGKILL) in the middle of an upload. Sends the header and `--chunks` mesh
// chunks of a floor at `--y-m`, prints "sent N chunks", then waits to be killed.
//   footfall-test-upload-child --server ADDR --level ID [--chunks N] [--y-m Y]
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "footfall/v1/level.grpc.pb.h"

namespace pb = ::footfall::v1;

int main(int argc, char** argv) {
  std::string server, level_id;
  int chunks = 3;
  float y_m = 5.0f;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--server") server = argv[i + 1];
    if (flag == "--level") level_id = argv[i + 1];
    if (flag == "--chunks") chunks = std::atoi(argv[i + 1]);
    if (flag == "--y-m") y_m = static_cast<float>(std::atof(argv[i + 1]));
  }
  if (server.empty() || level_id.empty()) {
    std::fprintf(stderr, "usage: %s --server ADDR --level ID [--chunks N] [--y-m Y]\n", argv[0]);
    return 2;
  }
  auto stub =
      pb::LevelService::NewStub(grpc::CreateChannel(server, grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(5));
  pb::LevelInfo info;
  auto writer = stub->UploadLevel(&context, &info);
  pb::UploadLevelChunk header;
  header.mutable_header()->set_level_id(level_id);
  if (!writer->Write(header)) return 1;
  // A 20 m floor of 10 x 10 quads per chunk.
  pb::UploadLevelChunk chunk;
  pb::MeshChunk* mesh = chunk.mutable_mesh();
  constexpr int kCells = 10;
  for (int i = 0; i <= kCells; ++i) {
    for (int j = 0; j <= kCells; ++j) {
      for (float v : {-10.0f + 2.0f * i, y_m, -10.0f + 2.0f * j}) mesh->add_positions(v);
    }
  }
  for (int i = 0; i < kCells; ++i) {
    for (int j = 0; j < kCells; ++j) {
      const uint32_t a = i * (kCells + 1) + j, b = a + kCells + 1;
      for (uint32_t v : {a, b, b + 1, a, b + 1, a + 1}) mesh->add_indices(v);
    }
  }
  for (int c = 0; c < chunks; ++c) {
    if (!writer->Write(chunk)) return 1;
  }
  std::printf("sent %d chunks\n", chunks);
  std::fflush(stdout);
  for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));  // until killed
}
