// WorkerPool: every chunk runs once, done() runs once after all of them, and the thread that
// hands the work over takes part in it without waiting for the pool's threads.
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
  // Two chunks that block until released, handed over by a thread of their own: it runs one, the
  // pool's one thread the other.
  std::mutex gate_mutex;
  std::condition_variable gate_cv;
  int blocked = 0;
  bool release = false;
  std::thread other([&] {
    pool.ParallelFor(
        2, 2,
        [&](size_t, size_t) {
          std::unique_lock lock(gate_mutex);
          ++blocked;
          gate_cv.notify_all();
          gate_cv.wait(lock, [&] { return release; });
        },
        [] {});
  });
  {
    std::unique_lock lock(gate_mutex);
    ASSERT_TRUE(gate_cv.wait_for(lock, std::chrono::seconds(10), [&] { return blocked == 2; }));
  }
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
  {
    std::lock_guard lock(gate_mutex);
    release = true;
  }
  gate_cv.notify_all();
  other.join();
}

}  // namespace
}  // namespace footfall::testing
