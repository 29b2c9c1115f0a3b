# One tick's Delta command as the arm controller decided it (omnid.control.types.ArmCommand),
# with the sequence number the link sent it under: the telemetry's applied_sequence (see
# DeltaRawTelemetry) says when the firmware applied it.
std_msgs/Header header
string mode                  # brake, hold or torque (omnid.control.types.ArmMode values)
float64[3] torques           # Nm, joint torque set-points (zeros unless mode is torque)
bool release_brakes          # the command asks the firmware to release its brakes
float64[3] f_com             # N, the wrist force the torques realise: on the payload, delta_base axes
string reason                # why this command (a refusal, a safety trigger); '' in normal running
uint32 sequence              # the link's sequence number of the frame that carried this command
