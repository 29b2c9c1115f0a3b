# omnid3 of sim/paper_plant.yaml: its calibration, fitted by `omnid calibrate robot` from its
# own simulated routine (`python3 -m omnid sim-calibrate`; do not edit).
robot: omnid3
serial: 3
proximal_zero: [3186, 8386104, 3225]
spring_zero: [2382, 352, -938]
gimbal_zero: [0, 0, 0]
stiffness: [60.4119, 60.6007, 59.3536]
fit:
  bag: omnid3_calibration.bag
  stiffness_stderr: [0.141, 0.1394, 0.1445]
  fit_residual_Nm: [0.00465, 0.00458, 0.00486]
  friction_band_Nm: [0.02987, 0.02976, 0.0303]
  joint_friction_Nm: [0.03641, 0.03614, 0.03764]
  arm_weight_offset_Nm: [-0.02612, -0.02621, -0.02417]
  loads_kg: [0.5, 1.5, 2.5, 3.5, 2.5, 1.5, 0.5]
