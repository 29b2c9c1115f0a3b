# omnid3 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid3
proximal_zero: [3186, 8386104, 3225]
spring_zero: [2382, 352, -938]
gimbal_zero: [0, 0, 0]
stiffness: [60.2039, 60.3831, 59.1957]
fit:
  bag: omnid3_calibration.bag
  stiffness_stderr: [0.1776, 0.1792, 0.1645]
  fit_residual_Nm: [0.00587, 0.00591, 0.00555]
  friction_band_Nm: [0.02987, 0.02976, 0.0303]
  joint_friction_Nm: [0.00764, 0.00749, 0.00827]
  arm_weight_offset_Nm: [-0.01825, -0.01773, -0.01939]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
