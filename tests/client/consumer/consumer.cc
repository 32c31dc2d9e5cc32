// Uses the installed C++ API without a server: options, engine frames, an offline client.
#include <footfall/client.h>
#include <footfall/engine_frame.h>

#include <cstdio>

int main() {
  const footfall::Vec3 p =
      footfall::PositionToCanonical(footfall::EngineFrame::kUnreal, {100, 0, 0});
  footfall::ClientOptions options;
  options.connect_timeout = std::chrono::milliseconds(0);
  options.require_connection = false;
  auto client = footfall::Client::Connect("127.0.0.1:1", options);
  if (!client.ok() || p.x != 1.0f) return 1;
  std::printf("consumer: ok\n");
  return 0;
}
