#include "tests/bench/echo_server.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace footfall::bench {
namespace {

// Mirrors service::PlacementService's StreamReactor: one read always in flight; while a message
// is being written, the newest one read waits (an older waiting one is dropped, latest wins).
class EchoReactor final : public grpc::ServerBidiReactor<EchoMessage, EchoMessage> {
 public:
  EchoReactor() { StartRead(&read_); }

  void OnReadDone(bool ok) override {
    bool write = false, finish = false;
    {
      std::lock_guard lock(mutex_);
      if (!ok) {
        reads_done_ = true;
        finish = !busy_;
      } else if (busy_) {
        std::swap(pending_, read_);
        has_pending_ = true;
      } else {
        busy_ = true;
        std::swap(write_, read_);
        write = true;
      }
    }
    if (finish) {
      FinishOnce(grpc::Status::OK);
      return;
    }
    if (ok) StartRead(&read_);
    if (write) StartWrite(&write_);
  }

  void OnWriteDone(bool ok) override {
    bool write = false, finish = false;
    {
      std::lock_guard lock(mutex_);
      if (!ok) {
        finish = true;
      } else if (has_pending_) {
        std::swap(write_, pending_);
        has_pending_ = false;
        write = true;
      } else {
        busy_ = false;
        finish = reads_done_;
      }
    }
    if (write) StartWrite(&write_);
    if (finish) FinishOnce(grpc::Status::OK);
  }

  void OnDone() override { delete this; }

 private:
  void FinishOnce(const grpc::Status& status) {
    if (!finished_.exchange(true)) Finish(status);
  }

  EchoMessage read_, pending_, write_;
  std::mutex mutex_;
  bool busy_ = false;
  bool has_pending_ = false;
  bool reads_done_ = false;
  std::atomic<bool> finished_{false};
};

}  // namespace

class EchoServer::Service final : public Echo::CallbackService {
  grpc::ServerBidiReactor<EchoMessage, EchoMessage>* Stream(grpc::CallbackServerContext*) override {
    return new EchoReactor();
  }
};

class EchoServer::SyncService final : public EchoSync::Service {
  grpc::Status Ping(grpc::ServerContext*, const EchoMessage* request,
                    EchoMessage* response) override {
    *response = *request;
    return grpc::Status::OK;
  }
};

EchoServer::EchoServer(bool with_sync_service, int max_message_bytes)
    : service_(std::make_unique<Service>()) {
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.SetMaxReceiveMessageSize(max_message_bytes);
  builder.SetMaxSendMessageSize(max_message_bytes);
  builder.RegisterService(service_.get());
  if (with_sync_service) {
    sync_service_ = std::make_unique<SyncService>();
    builder.RegisterService(sync_service_.get());
  }
  server_ = builder.BuildAndStart();
  if (!server_ || port == 0) {
    std::fprintf(stderr, "echo server: cannot listen on 127.0.0.1:0\n");
    std::abort();
  }
  address_ = "127.0.0.1:" + std::to_string(port);
}

EchoServer::~EchoServer() {
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
}

EchoMessage MakeEchoMessage(size_t bytes) {
  EchoMessage message;
  size_t payload = bytes > 2 ? bytes - 2 : 0;
  message.set_payload(std::string(payload, 'x'));
  while (payload > 0 && message.ByteSizeLong() > bytes) {
    message.set_payload(std::string(--payload, 'x'));
  }
  return message;
}

}  // namespace footfall::bench
