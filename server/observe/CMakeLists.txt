# footfall::observe: what operators and people see of a running server, over HTTP: Prometheus
# metrics (prometheus-cpp) and the live viewer (civetweb, three.js from Debian's libjs-three).
# Reads the service ring's counters and FrameFeed; nothing here is on the per-frame path.
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(civetweb CONFIG REQUIRED)

file(READ web/index.html FOOTFALL_VIEWER_HTML)
file(READ web/viewer.js FOOTFALL_VIEWER_JS)
configure_file(viewer_page.cc.in ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS web/index.html web/viewer.js)

add_library(footfall_observe STATIC
  metrics_endpoint.cc
  viewer_server.cc
  ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cc
)
add_library(footfall::observe ALIAS footfall_observe)
footfall_warnings(footfall_observe)
target_include_directories(footfall_observe PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(footfall_observe PUBLIC footfall::service PRIVATE prometheus-cpp::pull
                      prometheus-cpp::core civetweb::civetweb fmt::fmt spdlog::spdlog)
