# Offline tools built on the level ring.
add_executable(footfall-render render_level_main.cc svg_render.cc)
footfall_warnings(footfall-render)
target_link_libraries(footfall-render PRIVATE footfall::level CLI11::CLI11 spdlog::spdlog)
