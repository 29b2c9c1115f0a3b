# Plant-error profile drawn by omnid.sim.plant_errors.generate(seed=2024): the truth the
# simulated robots differ from their own model by.  SI units (Nm, N, m, s); gains and
# mass scales are fractions.  Regenerate, do not hand-edit.
seed: 2024
com_error: [0.009606, 0.001702, 0.002199]
base_lag: 0.0972
robots:
- torque_bias: [0.03169, 0.07168, -0.11227]
  torque_gain_error: [-0.01825, -0.0118, -0.01576]
  stiction: 0.8091
  coulomb: 0.6473
  mass_scale: [1.01794, 0.99738, 0.99483, 0.95191, 1.02526, 1.01024]
  wheel_slip: 0.0041
  geometry: [-0.0002807, -8.7e-05, 0.0004766, -0.0004111, -2.07e-05, 0.0004876, -0.0003019,
    0.0004117, 5.83e-05, 0.0002832, -0.0001975, -0.0001027, -0.0004081]
  gimbal_friction: [0.02735, 0.0062, 0.01613]
- torque_bias: [0.16624, 0.05917, 0.03839]
  torque_gain_error: [-0.00203, -0.01099, 0.00681]
  stiction: 0.815
  coulomb: 0.652
  mass_scale: [0.9758, 0.95955, 1.04609, 0.97518, 0.97822, 1.02683]
  wheel_slip: 0.0266
  geometry: [6.19e-05, -0.0001363, 0.0001945, 0.0004234, -0.0004694, -0.0003786, -0.0002681,
    0.0001429, -0.0002641, 0.0004669, -0.0003508, -0.0004531, -5.91e-05]
  gimbal_friction: [0.02206, 0.02698, 0.02207]
- torque_bias: [0.10725, 0.01585, -0.04223]
  torque_gain_error: [-0.00473, -0.00857, 0.00961]
  stiction: 0.4673
  coulomb: 0.3738
  mass_scale: [0.99377, 1.03835, 0.97893, 1.02845, 1.0259, 0.99178]
  wheel_slip: 0.028
  geometry: [2.03e-05, -3.3e-05, -0.0002426, 8.0e-06, 7.45e-05, -9.9e-06, -0.0002928,
    -4.91e-05, 0.0004399, -0.0001882, -0.000477, -0.0002509, -0.000578]
  gimbal_friction: [0.01007, 0.02177, 0.02356]
- torque_bias: [-0.09872, -0.02876, -0.15683]
  torque_gain_error: [0.00386, 0.01349, 0.0157]
  stiction: 0.4404
  coulomb: 0.3523
  mass_scale: [1.00024, 1.03954, 0.97559, 1.03672, 0.95165, 1.00525]
  wheel_slip: 0.0134
  geometry: [0.0003546, -0.0004157, -0.00033, 0.0004759, -0.0004976, -4.23e-05, -0.0004496,
    0.0001518, 0.0004963, -3.68e-05, -0.0001279, 0.0001619, 0.0003473]
  gimbal_friction: [0.01994, 0.01969, 0.00742]
