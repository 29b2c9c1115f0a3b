# A 24 kg table carried by five Omnids (issue 16's table; the table_float scenario): a top of
# about 1.6 x 0.9 m, its COM 0.24 m off the centre of the grasps (a heavy drawer unit at one
# end), grasped at two heights (the corners under the top's edge, the fifth 4 cm lower on the
# drawer unit's frame at the end's middle), two of the wrists turned (their gimbals mounted 90 deg and -45 deg from the table's
# axes).  Inertia about the COM of a uniform 1.6 x 0.9 m plate: I_xx = m b^2 / 12,
# I_yy = m a^2 / 12, I_zz = m (a^2 + b^2) / 12.  SI units, rpy in rad.
name: table_24kg
mass: 24.0                   # kg
com: [0.40, 0.0, -0.01]      # m: the grasps' centre is (0.16, 0, 0.008)
inertia: [1.62, 0, 0, 0, 5.12, 0, 0, 0, 6.74]   # kg m^2
grasps:
  - {position: [0.8, 0.45, 0.0], rpy: [0.0, 0.0, 1.5707963]}
  - {position: [-0.8, 0.45, 0.0]}
  - {position: [-0.8, -0.45, 0.0]}
  - {position: [0.8, -0.45, 0.0], rpy: [0.0, 0.0, -0.7853982]}
  - {position: [0.8, 0.0, -0.04]}
