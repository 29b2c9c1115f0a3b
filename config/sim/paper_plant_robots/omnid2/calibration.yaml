# omnid2 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid2
serial: 2
proximal_zero: [3495, 315, 8384973]
spring_zero: [3693, 1314, 853]
gimbal_zero: [0, 0, 0]
stiffness: [60.3898, 60.8715, 59.3389]
fit:
  bag: omnid2_calibration.bag
  stiffness_stderr: [0.1271, 0.1243, 0.1359]
  fit_residual_Nm: [0.00419, 0.00406, 0.00457]
  friction_band_Nm: [0.02994, 0.02967, 0.03021]
  joint_friction_Nm: [0.06907, 0.06784, 0.07173]
  arm_weight_offset_Nm: [0.02563, 0.02554, 0.02946]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
