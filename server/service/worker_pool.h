// WorkerPool: a fixed set of threads that run chunks of a frame. The thread that hands a frame
// over solves chunks of it too until none is left unclaimed, then returns without waiting for
// the rest; the completion runs on the thread that finishes the last chunk. So a gRPC reaction
// thread works on its own frame (no wake-up stands between a frame and its first chunk), never on
// another stream's, and never waits for one.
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

  // Runs chunk(begin, end) over [0, count) split into about `chunks` ranges, then done() once,
  // on whichever thread finished last. Chunks are claimed one at a time by the calling thread and
  // by up to chunks - 1 of the pool's threads; the caller returns once every chunk is claimed,
  // possibly before the pool's threads finish theirs, and done() may have run on the caller by
  // then. `chunk` must be safe to call concurrently on disjoint ranges; both functions must stay
  // valid until done() returns.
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
