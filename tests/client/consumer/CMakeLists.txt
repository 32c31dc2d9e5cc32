# A project outside footfall that uses the installed client: find_package, then link
# footfall::client from C++ and from C. It finds no gRPC or protobuf: it needs none.
cmake_minimum_required(VERSION 3.25)
project(footfall_consumer LANGUAGES C CXX)
find_package(footfall CONFIG REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE footfall::client)
add_executable(consumer_c consumer_c.c)
set_target_properties(consumer_c PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_link_libraries(consumer_c PRIVATE footfall::client)
