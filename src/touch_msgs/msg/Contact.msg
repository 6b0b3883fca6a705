# The robot's answer to one touch_msgs/ProbeTarget.
# Positions in the robot base frame given in header.frame_id; metres, newtons.

uint8 CONTACT=0      # force threshold reached (touch), or sweep completed / ended by a drop (sweep)
uint8 NO_CONTACT=1   # max_travel used up without reaching the force threshold (a hole deeper than expected, or off the object)
uint8 FAULT=2        # the target could not be executed; reason says why (unreachable, NaN, controller fault, ...)

std_msgs/Header header          # stamp = time of the trigger (or of the end of travel); frame_id = robot base frame
uint32 target_id                # the ProbeTarget this answers
uint8 status                    # CONTACT, NO_CONTACT or FAULT
string reason                   # human-readable detail; required for FAULT, empty otherwise

geometry_msgs/Point point       # m, robot frame: lowest point of the tip sphere along approach (tip centre + r * approach),
                                # from the robot's own forward kinematics at the trigger; for NO_CONTACT the end of travel
float64 force                   # N: contact force against the approach direction at the trigger (tared before the approach)
float64 travel                  # m: distance moved along approach from start until the trigger (or max_travel)

# MODE_SWEEP only: the tip's lowest point sampled every sample_spacing along the path, robot frame, in order.
geometry_msgs/Point[] samples   # m, robot frame
bool dropped                    # true when the sweep ended because the tip fell by drop_depth (into a hole); the last sample is after the drop
