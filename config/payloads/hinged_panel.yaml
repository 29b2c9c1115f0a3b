# An articulated payload like the paper's jointed one (Section "Multi-Omnid Multi-Human"): two
# panels joined by a hinge about the vertical axis through the payload origin; two Omnids hold
# body 0, one holds body 1.  The layout is Table II's hinged example.
name: hinged_panel
bodies:
  - {mass: 6.0, com: [0.45, 0.0, 0.0], inertia: [0.5, 0, 0, 0, 0.3, 0, 0, 0, 0.8]}
  - {mass: 4.0, com: [-0.45, 0.1, 0.0], inertia: [0.3, 0, 0, 0, 0.2, 0, 0, 0, 0.5]}
hinges:
  - {point: [0.0, 0.0, 0.0], axis: [0.0, 0.0, 1.0], parent: 0, child: 1}
grasps:
  - {position: [0.5, 0.3, 0.0], body: 0}
  - {position: [0.5, -0.3, 0.0], body: 0}
  - {position: [-0.5, 0.1, 0.0], body: 1}
