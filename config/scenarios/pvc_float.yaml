# Three Omnids float the paper's PVC pipe assembly (omnid.sim.scenarios.float_carry).
# Float start-up, then `quiet` s with no human (drift and tilt), then a human moves the payload
# `move.displacement` m along a minimum-jerk path in `move.duration` s.  SI units.
name: pvc_float
payload: payloads/pvc_pipes.yaml
plant: sim/paper_plant.yaml
startup_timeout: 4.0      # s
settle: 0.2               # s after every robot floats, before the quiet period
quiet: 10.0               # s
move:
  displacement: [0.5, 0.0, 0.0]   # m, world
  duration: 4.0           # s
  settle: 1.0             # s of holding the end point
  handle: [0.0, 0.0, 0.0] # m, payload frame
  kp: 200.0               # N/m, the hand's PD
  kd: 90.0                # N s/m
  max_force: 40.0         # N
  kr: 50.0                # Nm/rad: the hands grip and keep the payload level
  dr: 10.0                # Nm s/rad
recenter:
  kp_xy: 8.0              # 1/s: the bases keep the wrists within ~4 cm at a 0.23 m/s walk
  kd_xy: 0.2              # s
claims:
  drift_m: 0.005
  tilt_deg: 0.5
