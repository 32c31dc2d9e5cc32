// WorkerPool: every chunk runs once, done() runs once after all of them, and the thread that
// hands the work over takes part in it, in its own work only, without waiting for the pool's
// threads.
#include "server/service/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace footfall::testing {
namespace {

using service::WorkerPool;

// Waits (bounded) until `flag` is set under `mutex`.
bool WaitFor(std::mutex& mutex, std::condition_variable& cv, const bool& flag) {
  std::unique_lock lock(mutex);
  return cv.wait_for(lock, std::chrono::seconds(10), [&] { return flag; });
}

// Chunks that block until Release (at most 10 s each, so a failing test still ends), noting the
// threads that ran them.
class Gate {
 public:
  // A chunk body for ParallelFor.
  void Block(size_t, size_t) {
    std::unique_lock lock(mutex_);
    ran_on_.push_back(std::this_thread::get_id());
    cv_.notify_all();
    cv_.wait_for(lock, std::chrono::seconds(10), [&] { return released_; });
  }
  // Waits (at most 10 s) until `n` chunks are blocked; false if they never were.
  bool WaitBlocked(size_t n) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, std::chrono::seconds(10), [&] { return ran_on_.size() == n; });
  }
  std::vector<std::thread::id> ran_on() {
    std::lock_guard lock(mutex_);
    return ran_on_;
  }
  void Release() {
    {
      std::lock_guard lock(mutex_);
      released_ = true;
    }
    cv_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::thread::id> ran_on_;
  bool released_ = false;
};

TEST(WorkerPoolTest, EveryIndexRunsOnceThenDoneRunsOnce) {
  WorkerPool pool(2);
  for (size_t chunks : {1u, 2u, 7u, 16u, 1000u}) {
    std::vector<std::atomic<int>> runs(517);
    std::atomic<int> done_calls{0};
    std::mutex mutex;
    std::condition_variable cv;
    bool finished = false;
    bool all_ran_before_done = false;
    pool.ParallelFor(
        runs.size(), chunks,
        [&](size_t begin, size_t end) {
          for (size_t i = begin; i < end; ++i) runs[i].fetch_add(1);
        },
        [&] {
          bool all = true;
          for (const auto& r : runs) all = all && r.load() == 1;
          std::lock_guard lock(mutex);
          all_ran_before_done = all;
          ++done_calls;
          finished = true;
          cv.notify_one();
        });
    ASSERT_TRUE(WaitFor(mutex, cv, finished)) << chunks << " chunks";
    EXPECT_TRUE(all_ran_before_done) << chunks << " chunks";
    EXPECT_EQ(done_calls.load(), 1);
    for (const auto& r : runs) EXPECT_EQ(r.load(), 1);
  }
}

TEST(WorkerPoolTest, TheCallerSolvesItsFrameWhenThePoolIsBusy) {
  WorkerPool pool(1);
  Gate gate;
  // Two blocking chunks, handed over by a thread of their own: it runs one, the pool's one thread
  // the other.
  std::jthread other([&] {
    pool.ParallelFor(
        2, 2, [&](size_t b, size_t e) { gate.Block(b, e); }, [] {});
  });
  ASSERT_TRUE(gate.WaitBlocked(2));
  // Every thread of the pool is busy: this frame is solved on this thread, and done() has run
  // by the time ParallelFor returns.
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<int> chunks_elsewhere{0};
  bool done = false;
  pool.ParallelFor(
      64, 8,
      [&](size_t, size_t) {
        if (std::this_thread::get_id() != caller) chunks_elsewhere.fetch_add(1);
      },
      [&] { done = true; });
  EXPECT_TRUE(done);
  EXPECT_EQ(chunks_elsewhere.load(), 0);
  gate.Release();
}

TEST(WorkerPoolTest, TheCallerNeverRunsAnotherCallersChunks) {
  WorkerPool pool(1);
  Gate gate;
  const auto blocking = [&](size_t b, size_t e) { gate.Block(b, e); };
  // W holds its caller and the pool's one thread.
  std::jthread w([&] { pool.ParallelFor(2, 2, blocking, [] {}); });
  ASSERT_TRUE(gate.WaitBlocked(2));
  // X holds its caller in its first chunk; its second chunk waits, unclaimed, for the pool.
  std::jthread x([&] { pool.ParallelFor(2, 2, blocking, [] {}); });
  ASSERT_TRUE(gate.WaitBlocked(3));
  // Y, from this thread, runs its own chunks only: it returns at once, done.
  bool done = false;
  pool.ParallelFor(
      8, 8, [](size_t, size_t) {}, [&] { done = true; });
  EXPECT_TRUE(done);
  const std::vector<std::thread::id> ran_on = gate.ran_on();
  EXPECT_EQ(ran_on.size(), 3u) << "this thread ran another caller's chunk";
  for (const std::thread::id& id : ran_on) EXPECT_NE(id, std::this_thread::get_id());
  gate.Release();
}

}  // namespace
}  // namespace footfall::testing
