# A large rigid panel carried by four Omnids (the four_robot_float scenario): 20 kg, about
# 2.0 x 1.2 x 0.05 m, grasped near its corners.  Inertia of a uniform plate about its COM:
# I_xx = m (b^2 + t^2) / 12, I_yy = m (a^2 + t^2) / 12, I_zz = m (a^2 + b^2) / 12.
name: large_panel
mass: 20.0                   # kg
com: [0.05, 0.03, 0.0]       # m, payload frame (slightly off the grasps' centre)
inertia: [2.404, 0, 0, 0, 6.671, 0, 0, 0, 9.067]   # kg m^2
grasps:
  - {position: [0.8, 0.5, 0.0]}
  - {position: [-0.8, 0.5, 0.0]}
  - {position: [-0.8, -0.5, 0.0]}
  - {position: [0.8, -0.5, 0.0]}
