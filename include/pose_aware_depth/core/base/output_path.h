#pragma once
// Outputs that replace only what the package wrote. Every tool asks checkOutputPath before it writes
// an output, a folder or a file:
// - never one of the run's own inputs, nor a folder that holds one (replacing it would destroy it);
// - something already there is replaced only when it is an output of the same kind that the package
//   itself wrote (a dataset folder with the format's meta.json, a model file with its contract, a bag
//   padepth wrote, ...: the caller's recogniser says), never a plain file where a folder goes, nor a
//   folder with other content;
// - a verb with --overwrite replaces an existing output only when it is given.
// "out/" and "out" are the same folder. An empty folder counts as absent.
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace pose_aware_depth {

/// "" when the existing `path` is an output of the expected kind that this package wrote (so it may be
/// replaced); otherwise what is there, in words ("a folder holding thesis.txt").
using OutputRecogniser = std::function<std::string(const std::string& path)>;

struct OutputRequest {
  std::string flag = "--out";   ///< names the output in messages
  std::string path;             ///< as given; trailing slashes are dropped
  bool folder = false;          ///< the output is a folder (else a file)
  std::string kind;             ///< what the run writes there, e.g. "a dataset folder"
  OutputRecogniser ours;        ///< null: anything already there is foreign
  bool overwrite_flag = false;  ///< the verb replaces an existing output only with --overwrite
  bool overwrite = false;       ///< --overwrite was given
  std::vector<std::pair<std::string, std::string>> inputs;  ///< (flag, path) that the same run reads
};

/// The path to write (trailing slashes dropped). Throws OutputRefusedError (error.h) naming the flag,
/// what is there and how to proceed when the output is, or holds, one of `inputs`, is of the other
/// shape (a file where a folder goes, or the reverse), holds something `ours` does not recognise, or
/// exists while the verb needs --overwrite and it was not given. Nothing is written or removed.
std::string checkOutputPath(const OutputRequest& request);

/// "a" for "a/" and "a//"; "/" stays "/".
std::string withoutTrailingSlash(const std::string& path);

/// A recogniser for files whose first bytes are `signature` (PNG, NumPy, TIFF ...): anything else is
/// described as "<what is there>, not <kind>".
OutputRecogniser fileWithSignature(const std::string& signature, const std::string& kind);

/// The request for a file output (flag, path, kind) whose existing files `ours` recognises.
OutputRequest recognisedFileOutput(const std::string& flag, const std::string& path, const std::string& kind,
                                   OutputRecogniser ours);
/// The request for a file output whose files start with `signature` (fileWithSignature).
OutputRequest fileOutput(const std::string& flag, const std::string& path, const std::string& signature,
                         const std::string& kind);

/// What is at `path`, for messages: "a file of 12 bytes", "a folder holding thesis.txt and notes/",
/// "an empty folder", "nothing".
std::string describePath(const std::string& path);

/// Entries of a folder that are not in `allowed` (names; a trailing '/' in `allowed` means a folder of
/// that name), sorted; empty when it holds nothing else.
std::vector<std::string> unexpectedEntries(const std::string& dir, const std::vector<std::string>& allowed);

}  // namespace pose_aware_depth
