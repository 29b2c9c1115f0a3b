# One controller's whole state (omnid.control: ArmController.snapshot() or Recenterer.snapshot()),
# so that a replay can start in the middle of a bag: restore() it into a fresh controller of the
# same configuration, payload and grasp, then feed that the recorded ticks from `tick` on (each
# tick's mode requests first, then its measurement); its commands are the recorded ones exactly.
std_msgs/Header header
string controller            # "arm" or "recenter"
string state_json            # the snapshot dict as JSON
uint32 tick                  # the control tick it was taken before
