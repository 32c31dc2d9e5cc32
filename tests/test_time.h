// How long a test waits for work that must finish (a call's deadline, a child process's exit),
// scaled under ThreadSanitizer. TSan checks every memory access and every synchronisation of the
// instrumented code (the server, the client and the tests): the same work takes several times
// as long (seen here: the 50 MB upload and two stream tests ran past their deadlines at load 14;
// at load 12 the 50 MB upload was ended by the server's 30 s upload idle limit). The waits are
// scaled, never the assertions: what must finish still must, only later. Limits that are the
// thing under test (an upload's idle timeout, SIGTERM's 2 s) are not waits and are not scaled.
#pragma once

#include <chrono>

namespace footfall::testing {

#if defined(__SANITIZE_THREAD__)  // gcc -fsanitize=thread
#define FOOTFALL_TEST_UNDER_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)  // clang -fsanitize=thread
#define FOOTFALL_TEST_UNDER_TSAN 1
#endif
#endif

// TSan's documented slowdown is 5 to 15 times; 10 for the waits of work that must finish.
#if defined(FOOTFALL_TEST_UNDER_TSAN)
inline constexpr int kWaitScale = 10;
#else
inline constexpr int kWaitScale = 1;
#endif

// `wait` (any duration) times kWaitScale.
template <typename Rep, typename Period>
constexpr std::chrono::duration<Rep, Period> ScaledWait(std::chrono::duration<Rep, Period> wait) {
  return wait * kWaitScale;
}

// `ms` milliseconds times kWaitScale, in milliseconds.
constexpr int ScaledWaitMs(int ms) { return ms * kWaitScale; }

}  // namespace footfall::testing
