# The robot calibration routine on one simulated Omnid (omnid.sim.robot_calibration): home jig,
# springs relaxed from both sides, then masses hung at the wrist up and down.  The recording is
# what `omnid calibrate robot` fits.  The plant's springs, masses and wrist friction are the
# profile's robot `robot`; the encoder mount offsets below are what only a calibration finds.
name: robot_calibration
plant: sim/paper_plant.yaml
robot: 1                        # the profile's robot (its biggest spring-zero error, 2.8 mrad)
encoder_offset_mrad: [1.8, -2.5, 0.9]   # each proximal encoder's mount offset
gimbal_offset_ticks: [5, -3, 2]         # the gimbal encoders' (12-bit counts)
motor_friction_Nm: 0.03         # an unpowered actuator's Coulomb friction at the joint
operator_delay: 0.3             # s the operator takes to do what is asked
max_duration: 120.0             # s
routine:                        # omnid.driver.robot_calibration.RoutineConfig
  loads_kg: [0.5, 1.5, 2.5, 3.5]
  preload: 1.0
hang_time: 3.0                  # s over which the operator lowers each change of mass on
