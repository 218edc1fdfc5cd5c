#pragma once
// The one error type of the core: input that cannot be used. what() names the input, the problem
// and, where there is one, the fix, because it usually reaches a user through a CLI or a ROS log.
#include <stdexcept>
#include <string>

namespace pose_aware_depth {

class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace pose_aware_depth
