// libFuzzer target: the model contract JSON (model_contract.h ModelContract::fromJson), the file
// inside every .pt that says what the model expects. A contract that is accepted must stay within
// the documented bounds and survive a round trip through toJson().
#include "fuzz_support.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/inference/model_contract.h"

using pose_aware_depth::ModelContract;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ModelContract c = ModelContract::fromJson(text, "fuzz.pt");
    if (c.input_width < 1 || c.input_width > ModelContract::kMaxInputSide || c.input_height < 1 ||
        c.input_height > ModelContract::kMaxInputSide ||
        static_cast<long long>(c.input_width) * c.input_height > ModelContract::kMaxInputPixels ||
        c.input_channels < 1 || c.input_channels > ModelContract::kMaxInputChannels) {
      padepth_fuzz::broken("accepted an input size or channel count beyond the bounds");
    }
    if (c.isDepth() && !(c.depth_min_m > 0 && c.depth_max_m > c.depth_min_m && c.depth_max_m <= ModelContract::kMaxLengthM)) {
      padepth_fuzz::broken("accepted a depth range beyond the bounds");
    }
    const ModelContract again = ModelContract::fromJson(c.toJson(), "round trip");
    if (again.input_width != c.input_width || again.input_height != c.input_height ||
        again.input_channels != c.input_channels || again.pose_encoding != c.pose_encoding || again.kind != c.kind) {
      padepth_fuzz::broken("toJson() does not round-trip");
    }
    if (c.isDepth()) (void)c.inputSpec();
  } catch (const pose_aware_depth::InputError&) {
  }
  return 0;
}
