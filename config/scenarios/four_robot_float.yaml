# Four Omnids float one large panel with no human (statics with N > 3: minimum-norm shares).
name: four_robot_float
payload: payloads/large_panel.yaml
plant: sim/paper_plant.yaml
startup_timeout: 4.0      # s
settle: 0.2               # s after every robot floats
quiet: 10.0               # s with no human: drift and tilt
claims:
  drift_m: 0.005
  tilt_deg: 0.5
  support_min: 0.2        # fraction of each robot's capacity
  support_max: 0.9
