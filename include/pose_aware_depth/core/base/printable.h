#pragma once
// Bytes from a file or a message, made safe to quote in an error message: a corrupt or hostile input
// must not write control characters (terminal escape sequences, carriage returns, NULs) to a user's
// terminal or a ROS log, nor a megabyte-long "value".
#include <cstddef>
#include <string>
#include <string_view>

namespace pose_aware_depth {

/// `bytes` with every byte that is not printable escaped: \t \n \r \\ as such, other control bytes,
/// DEL and bytes that are not part of a well-formed UTF-8 sequence as \xNN (so valid UTF-8 text, e.g.
/// a file name with accents, stays readable). Longer input is cut after `max_bytes` input bytes and
/// ends in "... (N bytes)". The one copy of this rule: every reader quotes file or message content
/// through it.
std::string printable(std::string_view bytes, std::size_t max_bytes = 80);

}  // namespace pose_aware_depth
