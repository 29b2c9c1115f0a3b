# omnid2 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid2
proximal_zero: [3495, 315, 8384973]
spring_zero: [3693, 1314, 853]
gimbal_zero: [0, 0, 0]
stiffness: [60.5899, 61.0726, 59.5387]
fit:
  bag: omnid2_calibration.bag
  stiffness_stderr: [0.1742, 0.1736, 0.181]
  fit_residual_Nm: [0.00573, 0.00566, 0.00607]
  friction_band_Nm: [0.02994, 0.02967, 0.03021]
  joint_friction_Nm: [0.07031, 0.06903, 0.07298]
  arm_weight_offset_Nm: [0.0152, 0.01515, 0.01884]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
