#include "server/service/worker_pool.h"

#include <algorithm>
#include <atomic>
#include <memory>

namespace footfall::service {

WorkerPool::WorkerPool(size_t threads) {
  threads_.reserve(std::max<size_t>(threads, 1));
  for (size_t i = 0; i < std::max<size_t>(threads, 1); ++i)
    threads_.emplace_back([this] { Run(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void WorkerPool::Run() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and drained
      task = std::move(queue_.front());
      queue_.pop_front();
    }
    task();
  }
}

void WorkerPool::ParallelFor(size_t count, size_t chunks, std::function<void(size_t, size_t)> chunk,
                             std::function<void()> done) {
  chunks = std::clamp<size_t>(chunks, 1, std::max<size_t>(count, 1));
  struct Shared {
    std::function<void(size_t, size_t)> chunk;
    std::function<void()> done;
    size_t count = 0, chunks = 0;
    std::atomic<size_t> next{0};  // the next chunk nobody has claimed
    std::atomic<size_t> remaining{0};
  };
  auto shared = std::make_shared<Shared>();
  shared->chunk = std::move(chunk);
  shared->done = std::move(done);
  shared->count = count;
  shared->chunks = chunks;
  shared->remaining.store(chunks);
  // Claims and runs this call's chunks until none is left unclaimed; whoever finishes the last
  // one runs done().
  const auto drain = [shared] {
    for (size_t i; (i = shared->next.fetch_add(1, std::memory_order_relaxed)) < shared->chunks;) {
      const size_t begin = shared->count * i / shared->chunks;
      const size_t end = shared->count * (i + 1) / shared->chunks;
      if (begin < end) shared->chunk(begin, end);
      if (shared->remaining.fetch_sub(1, std::memory_order_acq_rel) == 1) shared->done();
    }
  };
  const size_t helpers = std::min(chunks - 1, threads_.size());
  if (helpers > 0) {
    {
      std::lock_guard lock(mutex_);
      for (size_t i = 0; i < helpers; ++i) queue_.push_back(drain);
    }
    if (helpers == 1) {
      wake_.notify_one();
    } else {
      wake_.notify_all();
    }
  }
  drain();  // this thread takes part: only in this call's chunks
}

}  // namespace footfall::service
