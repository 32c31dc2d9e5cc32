#!/usr/bin/env bash
# The C++ suite under the sanitizers (CI runs this after scripts/test.sh), each in a build dir of
# its own, with gcc (the compiler of the suite):
#   build-asan  FOOTFALL_SANITIZE=address: ASan + UBSan (+ LeakSanitizer at exit), the whole C++
#               suite (labels core level service client bench replay)
#   build-tsan  FOOTFALL_SANITIZE=thread: TSan, the service, client and e2e tests (labels service,
#               client): the code with threads; the rest is single-threaded math and loaders
#   scripts/sanitize.sh [asan|tsan|all] [extra ctest args]    (default all)
# Any sanitizer report fails the test that produced it (halt_on_error, UBSan not recoverable).
# Labels other than the C++ ones (tests that need other tools: Unity, Python, Blender, ...) are
# never run here: the selection below names the C++ labels.
set -euo pipefail
cd "$(dirname "$0")/.."
which="${1:-all}"
if (($# > 0)); then shift; fi
data_dir="${FOOTFALL_DATA_DIR:-$(pwd)/../shared/data}"
cpp_labels='^(core|level|service|client|bench|replay)$'
threaded_labels='^(service|client)$'

# -O1 -g1 (line tables: every frame of a report has its file and line) and -DNDEBUG as the suite's
# RelWithDebInfo: the sanitizers' usual optimisation, and less compile time and memory than
# -O2 -g, which keeps CI well inside its time. -fno-omit-frame-pointer (FOOTFALL_SANITIZE) for
# whole stacks.
configure_and_build() {  # dir sanitizer [targets...]
  local dir="$1" sanitize="$2"
  shift 2
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFOOTFALL_SANITIZE="$sanitize" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
    -DFOOTFALL_DATA_DIR="$data_dir"
  if (($# > 0)); then
    cmake --build "$dir" -j2 --target "$@"
  else
    cmake --build "$dir" -j2
  fi
}

if [[ "$which" == asan || "$which" == all ]]; then
  configure_and_build build-asan address
  # quarantine_size_mb: ASan holds freed memory back (256 MiB by default) to catch a use after
  # free. The backpressure test bounds the growth of resident memory to 64 MiB while 1,500 frames
  # of 2,000 characters go through: with the default quarantine the server grew 187 MB and the
  # client 262 MB (freed frames held back, not kept), with 16 MiB 9.6 and 7.3 MB. 16 MiB still
  # catches a use of any of the last few dozen freed frames. detect_stack_use_after_return: off
  # (the default of gcc 12's ASan; its fake stacks for gRPC's threads cost memory).
  ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:quarantine_size_mb=16:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=0" \
    LSAN_OPTIONS="suppressions=$(pwd)/scripts/lsan.supp:print_suppressions=0" \
    UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    ctest --test-dir build-asan --output-on-failure -j2 --timeout 900 -L "$cpp_labels" "$@"
fi

if [[ "$which" == tsan || "$which" == all ]]; then
  configure_and_build build-tsan thread footfall_service_tests footfall_server_binary_tests \
    footfall_security_tests footfall_client_engine_frame_tests footfall_client_internals_tests \
    footfall_client_tests footfall_client_security_tests footfall_e2e_tests \
    footfall_e2e_fault_tests
  TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$(pwd)/scripts/tsan.supp" \
    ctest --test-dir build-tsan --output-on-failure -j2 --timeout 900 -L "$threaded_labels" "$@"
fi
