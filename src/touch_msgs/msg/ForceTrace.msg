# The contact phase of one touch at the robot's control rate (the sim: every 1 ms step), from
# the start of the compliant descent to the trigger or the end of travel. Published just
# before the Contact with the same target_id; recorded, drawn by `touch-replay plot`.

std_msgs/Header header          # stamp = the Contact's stamp (the debounced trigger, or the end of travel), on the robot's clock (sim time in the sim); frame_id = robot base frame
uint32 target_id                # the ProbeTarget (and Contact) this trace belongs to
uint8 status                    # Contact.status of the touch (CONTACT, NO_CONTACT, FAULT)
float64 force_threshold         # N: the target's force_threshold

float32[] time                  # s relative to header.stamp (<= 0: the descent before the trigger), one entry per sample
float32[] force                 # N: tared force against the approach direction (what the trigger compares with the threshold)
float32[] travel                # m: tip travel along the approach from the target's start point
