// The stream limits: --max-streams (all clients) and --max-streams-per-connection. A stream over
// a limit is refused at once with RESOURCE_EXHAUSTED naming the limit and its value; closing a
// stream frees its place.
#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "tests/service/test_server.h"

namespace footfall::testing {
namespace {

using ::testing::HasSubstr;

// One open stream that has been answered once (so the server has admitted it).
struct OpenStream {
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReaderWriter<pb::PoseFrame, pb::CorrectionFrame>> stream;
};

// Opens a stream and sends one empty frame on the demo level; the answer (or the refusal) is
// read. Returns the stream when answered, else its final status in *refusal.
std::unique_ptr<OpenStream> Open(pb::FootPlacementService::Stub* stub, grpc::Status* refusal) {
  auto open = std::make_unique<OpenStream>();
  SetDeadline(&open->context);
  open->stream = stub->StreamCorrections(&open->context);
  pb::PoseFrame frame;
  frame.set_level_id("demo");
  frame.set_frame_id(1);
  open->stream->Write(frame);
  pb::CorrectionFrame answer;
  if (open->stream->Read(&answer)) return open;
  *refusal = open->stream->Finish();
  return nullptr;
}

void Close(std::unique_ptr<OpenStream> open) {
  open->stream->WritesDone();
  pb::CorrectionFrame answer;
  while (open->stream->Read(&answer)) {
  }
  EXPECT_TRUE(open->stream->Finish().ok());
}

// A channel of its own: a new connection, not shared with other channels of this process.
std::shared_ptr<grpc::Channel> OwnConnection(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

class StreamLimitsTest : public ServerTest {
 protected:
  void Configure(service::ServerOptions* options) override {
    options->limits.max_streams = 3;
    options->limits.max_streams_per_connection = 2;
  }
};

TEST_F(StreamLimitsTest, AStreamOverALimitIsRefusedNamingTheLimitAndClosingOneFreesItsPlace) {
  auto first = pb::FootPlacementService::NewStub(OwnConnection(server_->address()));
  auto second = pb::FootPlacementService::NewStub(OwnConnection(server_->address()));
  grpc::Status refusal;
  std::vector<std::unique_ptr<OpenStream>> open;
  for (int i = 0; i < 2; ++i) {
    open.push_back(Open(first.get(), &refusal));
    ASSERT_NE(open.back(), nullptr) << refusal.error_message();
  }
  // A third on the same connection: over the per-connection limit.
  ASSERT_EQ(Open(first.get(), &refusal), nullptr);
  EXPECT_EQ(refusal.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(refusal.error_message(), HasSubstr("max_streams_per_connection 2"));

  // Another connection may open one more: then the server's total is reached.
  open.push_back(Open(second.get(), &refusal));
  ASSERT_NE(open.back(), nullptr) << refusal.error_message();
  ASSERT_EQ(Open(second.get(), &refusal), nullptr);
  EXPECT_EQ(refusal.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(refusal.error_message(), HasSubstr("max_streams 3"));

  // Unary calls are not streams: still answered.
  pb::CorrectionFrame answer;
  pb::PoseFrame frame;
  frame.set_level_id("demo");
  EXPECT_TRUE(Correct(frame, &answer).ok());

  // A closed stream frees its place (the server counts it out once the call is done).
  Close(std::move(open.front()));
  open.erase(open.begin());
  std::unique_ptr<OpenStream> again;
  for (int attempt = 0; attempt < 100 && !again; ++attempt) {
    again = Open(first.get(), &refusal);
    if (!again) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_NE(again, nullptr) << refusal.error_message();
  Close(std::move(again));
  for (auto& stream : open) Close(std::move(stream));
}

}  // namespace
}  // namespace footfall::testing
