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
    std::atomic<size_t> remaining;
  };
  auto shared = std::make_shared<Shared>();
  shared->chunk = std::move(chunk);
  shared->done = std::move(done);
  shared->remaining.store(chunks);
  {
    std::lock_guard lock(mutex_);
    for (size_t i = 0; i < chunks; ++i) {
      const size_t begin = count * i / chunks;
      const size_t end = count * (i + 1) / chunks;
      queue_.push_back([shared, begin, end] {
        if (begin < end) shared->chunk(begin, end);
        if (shared->remaining.fetch_sub(1, std::memory_order_acq_rel) == 1) shared->done();
      });
    }
  }
  if (chunks > 1) wake_.notify_all();
  Help();
}

void WorkerPool::Help() {
  for (;;) {
    std::function<void()> task;
    {
      std::lock_guard lock(mutex_);
      if (queue_.empty()) return;
      task = std::move(queue_.front());
      queue_.pop_front();
    }
    task();
  }
}

}  // namespace footfall::service
