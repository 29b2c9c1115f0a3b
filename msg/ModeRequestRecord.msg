# A request for an arm mode (set_mode, the node's ~mode at start-up, a replay's own), applied in
# the link thread before control tick `tick` with the controller's answer: a replay applies the
# same request at the same tick and must get the same answer.
std_msgs/Header header
uint32 tick                  # the control tick it was applied before
string mode                  # brake, hold, gravity_comp, float, approx_float, impedance, motion
bool accepted
string reason                # why it was refused ('' when accepted)
