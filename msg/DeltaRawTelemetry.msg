# One telemetry reply of the Delta's top-level controller, as received, before conversion to SI
# units: the raw encoder ticks stay in bags so a recording can be re-converted with a new
# calibration.  Converted values travel as sensor_msgs/JointState.
std_msgs/Header header
uint32[3] proximal_ticks     # 23-bit absolute encoders, proximal joints (after the springs)
uint32[3] actuator_ticks     # 23-bit absolute encoders, actuator side (before the springs)
uint16[3] gimbal_ticks       # 12-bit absolute encoders, gimbal joints x, y, z
float32[3] joint_torques     # Nm, as measured by the joint controllers
uint16 status                # status bits, see docs/protocol.md
uint32 applied_sequence      # sequence number of the last command the firmware applied
uint32 firmware_time_us      # the controller's own clock, microseconds, wraps at 2^32
uint32 poll_sequence         # sequence number of the poll this reply answers
uint32 tick                  # the control tick that consumed it (DeltaState.tick, LinkRecord.tick)
