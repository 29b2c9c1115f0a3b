# A set point (impedance mode), trajectory (motion mode) or stop input (e-stop, team stop,
# resume: omnid.safety.stop) given to the Delta node, applied in the link thread before control
# tick `tick`: a replay applies the same input at the same tick.
std_msgs/Header header
uint32 tick                  # the control tick it was applied before
string kind                  # set_point, trajectory, estop, team_stop or resume
string data_json             # set_point: {"point": [x, y, z]} (m, delta_base); trajectory:
                             # {"waypoints": [[t, [x, y, z]], ...] (s from the tick's start,
                             # m), "shape": "minimum_jerk" or "cubic"}; estop: {"pressed":
                             # bool, "who": str}; team_stop: {"reason": str}; resume: {}
bool accepted
string reason                # why it was refused ('' when accepted)
