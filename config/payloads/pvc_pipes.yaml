# The paper's rigid PVC pipe assembly (Section "Multi-Omnid Single-Human Assembly"): 15.6 kg,
# carried by three Omnids.  Payload frame: origin at the assembly's centre, z up when level.
# Grasp positions are the gimbal centres in the payload frame (m); rpy the wrist frame's
# orientation relative to the payload frame (rad).  Geometry is a plausible layout, not measured.
name: pvc_pipes
mass: 15.6                   # kg
com: [0.05, 0.0, -0.02]      # m
inertia: [4.0, 0, 0, 0, 6.5, 0, 0, 0, 9.8]   # kg m^2 about the COM, row-major
grasps:
  - {position: [0.9, 0.0, 0.0]}
  - {position: [-0.45, 0.75, 0.0]}
  - {position: [-0.45, -0.75, 0.0]}
