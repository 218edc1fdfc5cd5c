# Self-check of the camera pose prior against the floor the depth prediction shows (README, "Pose
# self-check"). Published latched on ~pose_check, with the header of the newest frame of the window.
# Offsets are medians over the window of prior minus image; NaN where not measured.

std_msgs/Header header    # stamp and optical frame_id of the newest frame in the window
bool ready                # enough frames with a visible floor in the window for a verdict
bool ok                   # no disagreement above its threshold (true while not ready)
bool height_checked       # heights compared (a metric prediction without floor alignment)
float64 prior_height      # m, median camera height of the prior over the window
float64 image_height      # m, median camera height above the predicted floor (NaN: not comparable)
float64 pitch_offset_deg  # deg, median of prior pitch minus the predicted floor's pitch
float64 roll_offset_deg   # deg, median of prior roll minus the predicted floor's roll
int32 support             # median number of floor pixels (model grid) per observed frame
int32 window_frames       # frames in the window
int32 observed_frames     # of which showed a floor
string text               # one line: the agreement, or each disagreement with its likely cause
