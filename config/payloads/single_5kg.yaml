# A 5 kg load hung at one Omnid's wrist (the paper's single-Omnid deadband test).
name: single_5kg
mass: 5.0                    # kg
com: [0.0, 0.0, 0.0]         # m, at the gimbal centre
grasps:
  - {position: [0.0, 0.0, 0.0]}
