# A payload and a plant profile nobody wrote a test for, drawn from `seed`
# (omnid.sim.random_payload: 3-6 Omnids, 3-30 kg, the COM anywhere over the grasps' hull and
# +-5 cm vertical, grasps at heights within +-5 cm, wrists at any yaw; the plant's errors at
# plant_errors.generate's ranges).  The model predicts the verdict (feasible, or refused: which
# robot, why); the team must agree.  A feasible case floats, is guided 0.3 m turning 10 deg and
# let go, then shoved up with 20 N for 0.5 s and let go: issue 16's release checks after each.
# `omnid sim --scenario random_payload --seed N` runs any seed.  SI units, angles in degrees.
name: random_payload
seed: 1
startup_timeout: 4.0      # s
settle: 0.5               # s after every robot floats
hands_off: 10.0           # s after each release
team: true                # team coupling (the launch's team:=true): one robot's stop holds all
recenter:                 # pvc_float's bases, without their feedforward (omnid.yaml's 0):
  kp_xy: 8.0              # measured on seed 13 (4.4 kg on five), feedforward 0.9 kept the
  kd_xy: 0.2              # bases chasing their friction-carried wrists after the guide's
  feedforward: 0.0        # release, 108 mm until the drift guards held; with 0, 0.00 mm
  a_max: 3.0
