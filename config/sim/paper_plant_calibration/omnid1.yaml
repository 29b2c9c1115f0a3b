# omnid1 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid1
proximal_zero: [2811, 3765, 2616]
spring_zero: [704, 1592, -2494]
gimbal_zero: [0, 0, 0]
stiffness: [61.3038, 60.5468, 60.7745]
fit:
  bag: omnid1_calibration.bag
  stiffness_stderr: [0.1483, 0.1465, 0.1471]
  fit_residual_Nm: [0.00481, 0.00483, 0.00483]
  friction_band_Nm: [0.02944, 0.02964, 0.02953]
  joint_friction_Nm: [0.071, 0.07265, 0.07198]
  arm_weight_offset_Nm: [-0.00367, -0.00266, -0.00286]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
