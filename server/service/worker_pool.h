// WorkerPool: a fixed set of threads that run chunks of a frame. Work is handed off and the
// completion runs on the thread that finishes the last chunk, so a gRPC reaction thread never
// waits for a frame.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace footfall::service {

class WorkerPool {
 public:
  // `threads` >= 1. Threads start here and stop in the destructor (after queued work ran).
  explicit WorkerPool(size_t threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  size_t size() const { return threads_.size(); }

  // Runs chunk(begin, end) over [0, count) split into about `chunks` ranges, on the pool, then
  // done() once, on whichever pool thread finished last. Returns at once. `chunk` must be safe to
  // call concurrently on disjoint ranges; both functions must stay valid until done() returns.
  void ParallelFor(size_t count, size_t chunks, std::function<void(size_t, size_t)> chunk,
                   std::function<void()> done);

 private:
  void Run();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace footfall::service
