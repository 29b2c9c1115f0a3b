# omnid4 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid4
proximal_zero: [3373, 8387412, 3648]
spring_zero: [-2193, -639, -3484]
gimbal_zero: [0, 0, 0]
stiffness: [60.0216, 59.4091, 59.2122]
fit:
  bag: omnid4_calibration.bag
  stiffness_stderr: [0.1644, 0.1632, 0.1623]
  fit_residual_Nm: [0.00545, 0.00548, 0.00547]
  friction_band_Nm: [0.03012, 0.03039, 0.03048]
  joint_friction_Nm: [0.0344, 0.03513, 0.03536]
  arm_weight_offset_Nm: [-0.00653, -0.00659, -0.00633]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
