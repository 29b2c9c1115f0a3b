# omnid4 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid4
serial: 4
proximal_zero: [3373, 8387412, 3648]
spring_zero: [-2193, -639, -3484]
gimbal_zero: [0, 0, 0]
stiffness: [59.9501, 59.3397, 59.1435]
fit:
  bag: omnid4_calibration.bag
  stiffness_stderr: [0.0927, 0.0909, 0.09]
  fit_residual_Nm: [0.00308, 0.00305, 0.00304]
  friction_band_Nm: [0.03012, 0.03039, 0.03048]
  joint_friction_Nm: [0.0339, 0.0346, 0.03484]
  arm_weight_offset_Nm: [-0.00337, -0.00353, -0.0033]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
