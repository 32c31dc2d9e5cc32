// EchoServer: an in-process gRPC server on 127.0.0.1:0 with one bidi echo service, built the way
// service::Server builds footfall's (callback API, one ServerBidiReactor per stream keeping one
// read in flight, one write in flight, latest wins, the same message size limits). Its round trip
// is the floor of a StreamCorrections round trip on this machine: transport, HTTP/2, the
// callback threads and (de)serialization of the same number of bytes, without the work.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "footfall/bench/echo.grpc.pb.h"

namespace footfall::bench {

class EchoServer {
 public:
  // Listens on 127.0.0.1:0; aborts the process if the port cannot be opened. With
  // `with_sync_service` it also registers a sync-API service (EchoSync), as footfall's server
  // does (its LevelService), which makes gRPC start its sync-server poller threads.
  explicit EchoServer(bool with_sync_service = false, int max_message_bytes = 64 << 20);
  ~EchoServer();
  EchoServer(const EchoServer&) = delete;
  EchoServer& operator=(const EchoServer&) = delete;

  const std::string& address() const { return address_; }

 private:
  class Service;
  class SyncService;
  std::unique_ptr<Service> service_;
  std::unique_ptr<SyncService> sync_service_;
  std::unique_ptr<grpc::Server> server_;
  std::string address_;
};

// An EchoMessage of `bytes` serialized bytes (at least the 2 bytes of an empty payload's header).
EchoMessage MakeEchoMessage(size_t bytes);

}  // namespace footfall::bench
