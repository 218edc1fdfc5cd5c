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

/// An output path the run refuses to write (output_path.h): one of the run's own inputs, something the
/// package did not write, or an existing output without --overwrite. Nothing has been written when it
/// is thrown; tools exit 2 for it (the user picks another path), where other InputErrors exit 1.
class OutputRefusedError : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace pose_aware_depth
