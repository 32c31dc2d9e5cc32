// Helpers of the observe tests: HTTP over libcurl, free ports, lines in a server's log, and pose
// frames of standing characters on the demo level's flat lane sent with the raw protos (so a
// test knows exactly how many frames, characters and feet it sent).
#pragma once

#include <arpa/inet.h>
#include <curl/curl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include "footfall/v1/placement.grpc.pb.h"

namespace footfall::testing {

namespace pb = ::footfall::v1;

struct HttpResponse {
  long status = 0;  // 0: no answer (connection refused, timeout)
  std::string body;
};

// GET `url` with a timeout; status 0 when nothing answered.
inline HttpResponse HttpGet(const std::string& url, long timeout_ms = 5000) {
  HttpResponse response;
  CURL* curl = curl_easy_init();
  if (curl == nullptr) return response;
  curl_easy_setopt(curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, timeout_ms);
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(
      curl, CURLOPT_WRITEFUNCTION, +[](char* data, size_t size, size_t n, void* out) -> size_t {
        static_cast<std::string*>(out)->append(data, size * n);
        return size * n;
      });
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &response.body);
  if (curl_easy_perform(curl) == CURLE_OK) {
    curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &response.status);
  }
  curl_easy_cleanup(curl);
  return response;
}

// A port nothing listens on right now (bound to 127.0.0.1:0 and released).
inline int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address));
  socklen_t length = sizeof(address);
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  close(fd);
  return ntohs(address.sin_port);
}

// The rest of the line after `marker` in what `read_log` returns, waiting up to 20 s; "" if it
// never shows.
template <typename ReadLog>
std::string WaitForLine(ReadLog read_log, const std::string& marker) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string log = read_log();
    if (const size_t at = log.find(marker); at != std::string::npos) {
      const size_t end = log.find('\n', at);
      if (end != std::string::npos) return log.substr(at + marker.size(), end - at - marker.size());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return "";
}

inline void SetVec(pb::Vec3* v, float x, float y, float z) {
  v->set_x(x);
  v->set_y(y);
  v->set_z(z);
}

// `characters` standing characters (two feet each, contact 1) on the demo level's flat lane
// (z = 0, x from 1 m), walking slowly along +X with the frame's time.
inline pb::PoseFrame StandingFrame(int characters, uint64_t frame_id, const std::string& level) {
  pb::PoseFrame frame;
  frame.set_level_id(level);
  frame.set_frame_id(frame_id);
  frame.set_time_s(static_cast<double>(frame_id) / 60.0);
  const float walk_m = 0.01f * static_cast<float>(frame_id % 200);
  for (int i = 0; i < characters; ++i) {
    pb::CharacterPose* c = frame.add_characters();
    c->set_character_id(100 + static_cast<uint64_t>(i));
    const float x = 1.0f + 0.5f * static_cast<float>(i % 20) + walk_m;
    const float z = -0.5f + 0.25f * static_cast<float>(i / 20);
    SetVec(c->mutable_root_position(), x, 0.0f, z);
    c->mutable_root_rotation()->set_w(1.0f);
    for (float side : {-0.1f, 0.1f}) {
      pb::FootPose* foot = c->add_feet();
      // Alternate lifts so that feet differ (one planted, one a little above the ground).
      const float lift = side < 0 ? 0.0f : 0.02f * static_cast<float>(frame_id % 5);
      SetVec(foot->mutable_ankle_position(), x + side, 0.1f + lift, z);
      foot->mutable_ankle_rotation()->set_w(1.0f);
    }
  }
  return frame;
}

}  // namespace footfall::testing
