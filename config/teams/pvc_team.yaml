# A team file (omnid.config.load_team): the robots of one team and where each base starts in
# the team's `world` frame (x, y in m, yaw in rad: REP 103), for team_monitor's world ->
# <robot>/odom transforms (launch/team.launch world_frames:=true).  These are the PVC assembly's
# three grasps with each base under its grasp, as the simulator starts them.
payload: payloads/pvc_pipes.yaml
robots:
  omnid1: {grasp: 0, start: [0.9, 0.0, 0.0]}
  omnid2: {grasp: 1, start: [-0.45, 0.75, 0.0]}
  omnid3: {grasp: 2, start: [-0.45, -0.75, 0.0]}
