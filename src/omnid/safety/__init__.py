"""Hand-guiding safety, pure (no rospy): what a robot must guarantee while people guide the payload.

- ``constraints``: the OpenPHRI-style constraint stack on the payload's velocity and kinetic
  energy, turned into wrist damping within the force headroom the arm has left after supporting
  the payload (the support itself is never scaled), and the stop for an excess it cannot hold off.
- ``stop``: the stop that holds: its sources (e-stop, a released enabling input, the robot's own
  fault, a team stop, a lost team heartbeat), the hold it asks for, and the explicit resume.
- ``guards``: the oscillation observer.

Each robot is safe on its own: every piece here runs on one robot's own measurements; team
coupling (propagated stops, the heartbeat) is an input, never a dependency of the float loop.
"""
