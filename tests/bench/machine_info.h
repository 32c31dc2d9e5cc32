// What the benchmark ran on, and the resident memory probe the level build figures use.
#pragma once

#include <cstdint>
#include <string>

namespace footfall::bench {

struct MachineInfo {
  std::string cpu_model;       // /proc/cpuinfo "model name"
  unsigned cores = 0;          // std::thread::hardware_concurrency
  uint64_t memory_bytes = 0;   // MemTotal
  std::string grpc_version;    // grpc::Version()
  std::string embree_version;  // RTC_VERSION_STRING
  std::string protobuf_version;
  std::string load_average;  // /proc/loadavg at start: other work on a shared machine
};
MachineInfo ReadMachineInfo();

// Resident set size of this process right now, bytes (/proc/self/statm, field 2 x page size).
uint64_t ResidentBytes();

// Returns freed heap pages to the OS (malloc_trim), so that a following ResidentBytes() counts
// live memory, not the allocator's cache.
void TrimHeap();

}  // namespace footfall::bench
