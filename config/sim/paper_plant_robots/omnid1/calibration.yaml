# omnid1 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid1
serial: 1
proximal_zero: [2811, 3765, 2616]
spring_zero: [704, 1592, -2494]
gimbal_zero: [0, 0, 0]
stiffness: [61.447, 60.6897, 60.917]
fit:
  bag: omnid1_calibration.bag
  stiffness_stderr: [0.1522, 0.1468, 0.1456]
  fit_residual_Nm: [0.00493, 0.00483, 0.00476]
  friction_band_Nm: [0.02944, 0.02964, 0.02953]
  joint_friction_Nm: [0.0681, 0.06973, 0.06908]
  arm_weight_offset_Nm: [-0.00727, -0.00629, -0.00647]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
