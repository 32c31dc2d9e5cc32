add_subdirectory(core)
add_subdirectory(level)
add_subdirectory(service)
add_subdirectory(tools)

add_executable(footfall-server main.cc)
footfall_warnings(footfall-server)
target_link_libraries(footfall-server PRIVATE footfall::service CLI11::CLI11 spdlog::spdlog)
install(TARGETS footfall-server RUNTIME DESTINATION bin)
