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
uint32 tick                  # the control tick that decided it
# The terms of the wrist force asked for (omnid.control.arm_controller.TERMS; N, delta_base),
# before the torque limits shaped their sum into f_com; zeros unless mode is torque.
float64[3] f_manip           # the arm's own weight, -Lambda g
float64[3] f_support         # gravity_comp's f_res, float's f_pay + f_const, approx float's f_pay'
float64[3] f_spring          # approximate float's c (z0 - z)
float64[3] f_boundary        # f_rest inside the workspace sphere's band
float64[3] f_damping         # the wrist damping, -b xdot
float64[3] f_task            # the impedance or motion law's force
