// WorkerPool: a fixed set of threads that run chunks of a frame. The thread that hands a frame
// over runs chunks too until none are queued, then returns without waiting for the rest; the
// completion runs on the thread that finishes the last chunk. So a gRPC reaction thread works on
// its frame (no wake-up stands between a frame and its first chunk) but never waits for one.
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
  // on whichever thread finished last. The calling thread takes queued chunks (its own, or
  // another caller's) until the queue is empty, then returns, possibly before the pool's threads
  // finish theirs; done() may have run on the caller by then. `chunk` must be safe to call
  // concurrently on disjoint ranges; both functions must stay valid until done() returns.
  void ParallelFor(size_t count, size_t chunks, std::function<void(size_t, size_t)> chunk,
                   std::function<void()> done);

 private:
  void Run();
  // Pops and runs queued tasks on the calling thread until the queue is empty.
  void Help();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace footfall::service
