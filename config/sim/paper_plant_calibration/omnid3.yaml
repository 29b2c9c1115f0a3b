# omnid3 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid3
proximal_zero: [3186, 8386104, 3225]
spring_zero: [2382, 352, -938]
gimbal_zero: [0, 0, 0]
stiffness: [60.3168, 60.5031, 59.266]
fit:
  bag: omnid3_calibration.bag
  stiffness_stderr: [0.1447, 0.1449, 0.143]
  fit_residual_Nm: [0.00478, 0.00477, 0.00482]
  friction_band_Nm: [0.02987, 0.02976, 0.0303]
  joint_friction_Nm: [0.03743, 0.03718, 0.0386]
  arm_weight_offset_Nm: [-0.02027, -0.02022, -0.0187]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
