# One control tick of the robot calibration routine (omnid.driver.robot_calibration): its stage,
# the mass on the wrist, what it is doing, and what it asks of the operator.  `omnid calibrate
# robot` averages the raw telemetry (delta/raw) of the ticks whose state is `sample`.
std_msgs/Header header
uint32 tick                  # the control tick
string stage                 # jig, relax_up, relax_down, load
float64 load_kg              # the mass hung at the wrist, hanger included (0 in the jig)
string state                 # wait (for the operator), settle, sample, done, aborted
string prompt                # what the operator is asked to do (while waiting)
string reason                # why the routine aborted ('' otherwise)
