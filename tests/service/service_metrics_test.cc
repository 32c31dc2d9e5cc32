// GrpcMetrics and CallRecord: primed methods are the ones Find returns (without the mutex), other
// names get their own counters up to kMaxMethods, and a call is handled once.
#include "server/service/service_metrics.h"

#include <gtest/gtest.h>

#include <string>

namespace footfall::service {
namespace {

TEST(GrpcMetricsTest, PrimedMethodsAreFoundAndExportedBeforeTheirFirstCall) {
  GrpcMetrics grpc;
  grpc.Prime(kStreamCorrectionsMethod, "bidi_stream");
  grpc.Prime("/footfall.v1.FootPlacementService/Correct", "unary");
  ASSERT_EQ(grpc.Methods().size(), 2u);
  MethodMetrics* stream = grpc.Find(kStreamCorrectionsMethod, "ignored");
  EXPECT_EQ(stream->service, "footfall.v1.FootPlacementService");
  EXPECT_EQ(stream->method, "StreamCorrections");
  EXPECT_EQ(stream->type, "bidi_stream");
  EXPECT_EQ(grpc.Find(kStreamCorrectionsMethod, "unary"), stream);
  // A name that was not primed takes the locked path and is kept too.
  MethodMetrics* health = grpc.Find("/grpc.health.v1.Health/Check", "unary");
  EXPECT_EQ(health->method, "Check");
  EXPECT_EQ(grpc.Find("/grpc.health.v1.Health/Check", "unary"), health);
  EXPECT_EQ(grpc.Methods().size(), 3u);
}

TEST(GrpcMetricsTest, MadeUpNamesPastTheLimitShareOneEntry) {
  GrpcMetrics grpc;
  for (size_t i = 0; i < GrpcMetrics::kMaxMethods + 10; ++i) {
    grpc.Find("/made.Up/M" + std::to_string(i), "unary");
  }
  EXPECT_EQ(grpc.Methods().size(), GrpcMetrics::kMaxMethods + 1);  // + "other"
}

TEST(CallRecordTest, CountsStartedAndTheFirstHandledCodeOnly) {
  MethodMetrics method;
  {
    CallRecord call;
    call.Start(&method);
    call.Handled(grpc::StatusCode::RESOURCE_EXHAUSTED);
    call.Handled(grpc::StatusCode::CANCELLED);  // ignored: already handled
  }
  EXPECT_EQ(method.started.load(), 1u);
  EXPECT_EQ(method.handled[static_cast<size_t>(grpc::StatusCode::RESOURCE_EXHAUSTED)].load(), 1u);
  EXPECT_EQ(method.handled[static_cast<size_t>(grpc::StatusCode::CANCELLED)].load(), 0u);
  EXPECT_EQ(method.handling.Read().count, 1u);
  CallRecord off;  // metrics off: no method, nothing recorded, no crash
  off.Start(nullptr);
  off.Handled(grpc::StatusCode::OK);
}

}  // namespace
}  // namespace footfall::service
