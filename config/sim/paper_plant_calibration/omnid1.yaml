# omnid1 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid1
proximal_zero: [2811, 3765, 2616]
spring_zero: [704, 1592, -2494]
gimbal_zero: [0, 0, 0]
stiffness: [61.4022, 60.6514, 60.901]
fit:
  bag: omnid1_calibration.bag
  stiffness_stderr: [0.484, 0.4874, 0.5007]
  fit_residual_Nm: [0.01569, 0.01602, 0.01639]
  friction_band_Nm: [0.02944, 0.02964, 0.02953]
  joint_friction_Nm: [0.04376, 0.04535, 0.04452]
  arm_weight_offset_Nm: [-0.02147, -0.02099, -0.02249]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
