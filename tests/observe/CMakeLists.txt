# Metrics and the live viewer with the real programs: Debian's prometheus and promtool, Debian's
# headless chromium over the DevTools protocol (tests/observe/chromium.h).
find_package(CURL REQUIRED)
footfall_add_test(footfall_metrics_tests
  SOURCES metrics_prometheus_test.cc
  LIBS footfall::proto CURL::libcurl nlohmann_json::nlohmann_json
  LABELS metrics)
target_compile_definitions(footfall_metrics_tests PRIVATE
                           FOOTFALL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(footfall_metrics_tests footfall-server)
footfall_add_test(footfall_viewer_tests
  SOURCES viewer_isolation_test.cc viewer_browser_test.cc viewer_crowd_test.cc replay_serve_test.cc
  LIBS footfall::observe footfall::proto CURL::libcurl nlohmann_json::nlohmann_json
    OpenSSL::Crypto
  LABELS viewer)
add_dependencies(footfall_viewer_tests footfall-server footfall-demo)
if(TARGET footfall-replay)
  add_dependencies(footfall_viewer_tests footfall-replay)
endif()
