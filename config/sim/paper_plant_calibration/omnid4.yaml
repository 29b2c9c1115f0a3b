# omnid4 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid4
proximal_zero: [3373, 8387412, 3648]
spring_zero: [-2193, -639, -3484]
gimbal_zero: [0, 0, 0]
stiffness: [60.2498, 59.6313, 59.4364]
fit:
  bag: omnid4_calibration.bag
  stiffness_stderr: [0.1903, 0.1866, 0.1864]
  fit_residual_Nm: [0.00629, 0.00624, 0.00626]
  friction_band_Nm: [0.03012, 0.03039, 0.03048]
  joint_friction_Nm: [-0.00056, 0.00028, 0.0006]
  arm_weight_offset_Nm: [-0.02523, -0.02514, -0.025]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
