# A set point (impedance mode) or trajectory (motion mode) given to the Delta node, applied in the
# link thread before control tick `tick`: a replay applies the same input at the same tick.
std_msgs/Header header
uint32 tick                  # the control tick it was applied before
string kind                  # set_point or trajectory
string data_json             # set_point: {"point": [x, y, z]} (m, delta_base); trajectory:
                             # {"waypoints": [[t, [x, y, z]], ...] (s from the tick's start,
                             # m), "shape": "minimum_jerk" or "cubic"}
bool accepted
string reason                # why it was refused ('' when accepted)
