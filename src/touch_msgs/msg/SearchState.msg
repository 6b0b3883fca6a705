# What the localizer believes after each touch (feedback of touch_msgs/action/Localize, also published live).
# Positions in the robot base frame given in header.frame_id; metres, square metres, radians.

std_msgs/Header header          # stamp = time of this update; frame_id = robot base frame
string goal_id                  # UUID of the Localize goal (hex) this state belongs to
string method                   # method name, e.g. alg1, alg2, probabilistic, spiral_registration, infogain
uint32 touches                  # touches so far, the first included (a sweep counts as one)
geometry_msgs/Point estimate    # m, robot frame: current estimate of the hole opening (predicted insertion point)
float64 candidate_area          # m^2: area of the cells still consistent (probabilistic: holding 1 - epsilon of the belief)
string last_region              # name of the map region the last touch was classified as ("" before the first; "inconsistent" if none)
bool base_height_resolved       # true once the object's base height is known (given, or found by Algorithm 2)
float64 yaw                     # rad: estimated yaw of the object about the map normal (0 when the yaw is given)
bool yaw_observable             # false when the map's symmetry makes the yaw meaningless
