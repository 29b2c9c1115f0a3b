# The team monitor's view (omnid.team.monitor.TeamView): how the team holds the payload.
std_msgs/Header header        # frame_id: world
uint32 robots                 # robots heard from
float64 pose_residual         # m, RMS of the payload-pose fit to the wrists (NaN without a pose)
uint32 rank                   # payload manipulability rank (Table II)
uint32 n_p                    # payload dof: 6 + hinges
uint32 force_rank             # rank of the wrists' force map onto the payload
float64 collinearity          # its smallest / largest singular value: toward 0 as the wrists line up
float64[] wrist_stiffness     # N/m, largest eigenvalue of each wrist's K_i
float64 payload_translational_stiffness  # N/m, largest eigenvalue
float64 payload_rotational_stiffness     # Nm/rad, largest eigenvalue
string[] warnings             # what is wrong now: wrists nearly collinear, robots missing
string[] advice               # the passive stiffness over a safety bound (the hardware's, at this pose)
