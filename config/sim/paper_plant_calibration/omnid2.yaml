# omnid2 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid2
proximal_zero: [3495, 315, 8384973]
spring_zero: [3693, 1314, 853]
gimbal_zero: [0, 0, 0]
stiffness: [60.7221, 61.1879, 59.669]
fit:
  bag: omnid2_calibration.bag
  stiffness_stderr: [0.5387, 0.5449, 0.5162]
  fit_residual_Nm: [0.01767, 0.01772, 0.01727]
  friction_band_Nm: [0.02994, 0.02967, 0.03021]
  joint_friction_Nm: [0.04339, 0.04218, 0.04595]
  arm_weight_offset_Nm: [-0.00579, -0.00473, -0.00225]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
