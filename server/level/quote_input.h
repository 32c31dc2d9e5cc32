// QuoteInput: the one way to repeat user input (a path, an id, a token of a file) in a status
// message or a log line. Input is unbounded (a 100,000-character path, a 50 MB number in an OBJ
// line); a message that repeats it whole outgrows a client's metadata limit and floods the log.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace footfall::level {

// `input` made safe to quote: at most `max_chars` bytes of it, then "..." and the count of bytes
// left out ("...(99900 more bytes)") when it is longer; control bytes, DEL and backslash escaped
// (\n, \t, \0, \\, \xHH) so a quoted input never breaks a log line or hides a NUL. Bytes >= 0x80
// are kept (UTF-8 names stay readable); a cut may split a multi-byte character. The caller adds
// its own quotes. The result is at most about max_chars * 4 + 30 bytes long.
std::string QuoteInput(std::string_view input, size_t max_chars = 100);

}  // namespace footfall::level
