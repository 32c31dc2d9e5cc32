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

TEST(WorkerPoolTest, TheCallerNeverRunsAnotherCallersChunks) {
  WorkerPool pool(1);
  std::mutex mutex;
  std::condition_variable cv;
  int blocked = 0;
  bool release = false;
  // A chunk that blocks (at most 10 s) until released, noting the thread that ran it.
  std::vector<std::thread::id> ran_on;
  const auto blocking = [&](size_t, size_t) {
    std::unique_lock lock(mutex);
    ran_on.push_back(std::this_thread::get_id());
    ++blocked;
    cv.notify_all();
    cv.wait_for(lock, std::chrono::seconds(10), [&] { return release; });
  };
  const auto wait_blocked = [&](int n) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, std::chrono::seconds(10), [&] { return blocked == n; });
  };
  // W holds its caller and the pool's one thread.
  std::thread w([&] { pool.ParallelFor(2, 2, blocking, [] {}); });
  ASSERT_TRUE(wait_blocked(2));
  // X holds its caller in its first chunk; its second chunk waits, unclaimed, for the pool.
  std::thread x([&] { pool.ParallelFor(2, 2, blocking, [] {}); });
  ASSERT_TRUE(wait_blocked(3));
  // Y, from this thread, runs its own chunks only: it returns at once, done.
  bool done = false;
  pool.ParallelFor(
      8, 8, [](size_t, size_t) {}, [&] { done = true; });
  EXPECT_TRUE(done);
  {
    std::lock_guard lock(mutex);
    EXPECT_EQ(blocked, 3) << "this thread ran another caller's chunk";
    for (const std::thread::id& id : ran_on) EXPECT_NE(id, std::this_thread::get_id());
    release = true;
  }
  cv.notify_all();
  w.join();
  x.join();
}

}  // namespace
}  // namespace footfall::testing
