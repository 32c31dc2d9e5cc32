#include "server/level/quote_input.h"

#include <cstdio>

namespace footfall::level {

std::string QuoteInput(std::string_view input, size_t max_chars) {
  const std::string_view shown = input.substr(0, max_chars);
  std::string out;
  out.reserve(shown.size() + 32);
  for (const char c : shown) {
    const auto u = static_cast<unsigned char>(c);
    switch (c) {
      case '\\':
        out += "\\\\";
        continue;
      case '\n':
        out += "\\n";
        continue;
      case '\r':
        out += "\\r";
        continue;
      case '\t':
        out += "\\t";
        continue;
      case '\0':
        out += "\\0";
        continue;
      default:
        break;
    }
    if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out.push_back(c);
    }
  }
  if (input.size() > shown.size()) {
    out += "...(" + std::to_string(input.size() - shown.size()) + " more bytes)";
  }
  return out;
}

}  // namespace footfall::level
