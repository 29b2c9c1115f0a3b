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
- torque_bias: [0.16624, 0.05917, 0.03839]
  torque_gain_error: [-0.00203, -0.01099, 0.00681]
  stiction: 0.815
  coulomb: 0.652
  mass_scale: [0.9758, 0.95955, 1.04609, 0.97518, 0.97822, 1.02683]
  wheel_slip: 0.0266
- torque_bias: [0.10725, 0.01585, -0.04223]
  torque_gain_error: [-0.00473, -0.00857, 0.00961]
  stiction: 0.4673
  coulomb: 0.3738
  mass_scale: [0.99377, 1.03835, 0.97893, 1.02845, 1.0259, 0.99178]
  wheel_slip: 0.028
- torque_bias: [-0.09872, -0.02876, -0.15683]
  torque_gain_error: [0.00386, 0.01349, 0.0157]
  stiction: 0.4404
  coulomb: 0.3523
  mass_scale: [1.00024, 1.03954, 0.97559, 1.03672, 0.95165, 1.00525]
  wheel_slip: 0.0134
