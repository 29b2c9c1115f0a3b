# Parameters of one Omnid mocobot.  SI units, angles in radians (degrees in the comments only).
# Loaded by omnid.config.load_robot_config (tools) or from rosparam (nodes): one schema, one
# validator; a missing, mistyped or out-of-range value stops the program naming its key.
name: omnid

delta:
  # Table I of the paper gives the link lengths, limits and home pose.  Its base and platform
  # radii are not given; these are the Omnid design values (only their difference enters).
  base_radius: 0.18          # m, proximal joints from the base centre
  platform_radius: 0.062     # m, platform joints from the platform centre
  proximal_length: 0.200     # m
  distal_length: 0.368       # m, parallelogram length
  joint_min: -0.2617993878   # rad (-15 deg)
  joint_max: 1.7453292520    # rad (100 deg)
  home_theta: 0.6387905062   # rad (36.6 deg) on every leg
  # Gimbal centre height at home (Table I: (0, 0, 0.420) m).  The gimbal centre sits above the
  # platform-joint plane by an offset the paper does not give; it is derived from the home pose:
  #   rho      = R - r + L cos(theta_home)              = 0.118 + 0.2 cos 36.6 deg = 0.27860 m
  #   z_plat   = L sin(theta_home) + sqrt(l^2 - rho^2)  = 0.11923 + 0.24049      = 0.35972 m
  #   offset   = home_height - z_plat                   = 0.420 - 0.35972        = 0.06028 m
  # (set gimbal_offset explicitly to override the derivation).
  home_height: 0.420         # m
  workspace_radius: 0.15     # m, sphere about home inscribed in the workspace (Table I)
  boundary_band: 0.02        # m, band inside that sphere where boundary repulsion acts

sea:
  stiffness: 60.1            # Nm/rad, k of tau = k (phi - theta)
  torque_limit: 9.0          # Nm, continuous
  encoder_bits: 23           # absolute encoders on both sides of each spring

gimbal:
  encoder_bits: 12           # absolute encoders on the three gimbal joints

masses:
  # Lumped moving masses of the arm (estimates; weigh your arm and put its numbers here).
  proximal_mass: 0.35        # kg, each proximal link
  proximal_com_fraction: 0.5 # its COM as a fraction of the way from joint to elbow
  proximal_inertia: 0.0012   # kg m^2, about its own COM
  distal_mass: 0.15          # kg, each distal parallelogram pair (half at elbow, half at platform)
  platform_mass: 0.45        # kg
  gimbal_mass: 0.55          # kg, gimbal and wrist plate

base:
  # SuperDroid IG52-DB4 with 6-inch mecanum wheels, X roller layout.
  wheel_radius: 0.0762       # m
  half_track: 0.2159         # m, half the left-right wheel separation
  half_wheelbase: 0.1905     # m, half the front-rear wheel separation
  encoder_ticks_per_rev: 4096  # counts per wheel revolution (after the gearbox)

safety:
  # The paper's safety conditions (Section "Passive Compliance"): upper bounds on passive stiffness.
  max_wrist_stiffness: 2500.0             # N/m, largest eigenvalue of each K_i
  max_payload_stiffness: 7500.0           # N/m, translational block of the payload's K
  max_payload_rotational_stiffness: 2000.0  # Nm/rad, rotational block of the payload's K

stop:
  # The stop that holds (src/omnid/safety/stop.py): e-stop, enabling input, team coupling.
  require_enable: false      # a dead-man input (the node's `enable` topic) must be held to move
  enable_timeout: 0.25       # s without hearing it counts as released
  team: false                # team coupling: another robot's stop and a lost heartbeat stop it
  heartbeat_timeout: 0.5     # s without the team's heartbeat (team_monitor's /team/heartbeat)
  hold_within: 0.1           # s, the bound on reaching the hold after a stop

control:
  # The manipulator controller (src/omnid/control/arm_controller.py; docs/safe_states.md).
  startup:
    window: 0.5              # s, averaging window of the start-up measurements
    timeout: 3.0             # s without a still, steady window before the start-up is refused
    max_speed: 0.01          # m/s of the wrist counted as still
    max_spread: 3.0          # N of force deviation counted as steady
    stroke: 0.006            # m: after the window, two slow strokes up and back; the mean force
                             # of the second cancels the wrist's friction (0: the window alone)
    stroke_period: 0.8       # s, each of its two periods (the second is averaged)
    stroke_bandwidth: 2.5    # Hz, the servo that moves the wrist along it (on the weighed mass)
    stroke_damping_ratio: 0.7
    stroke_max_error: 0.005  # m off the stroke's path: abandoned, the still reading kept
  limits:
    torque_limit: 9.0        # Nm per joint (at most sea.torque_limit)
    max_force: 150.0         # N, bound on |f_com|
    max_torque_step: 1.0     # Nm per tick: bumpless switching
  boundary_stiffness: 1000.0 # N/m, f_rest inside the 2 cm band of the workspace sphere
  mass_tolerance: 0.05       # float start-up: measured load vs the file's share, fraction of the share
  wrist_damping: 0.0         # N s/m, optional viscous damping of the wrist
  velocity_filter: 0.02      # s, time constant of the wrist velocity estimate
  approx_spring: 200.0       # N/m, c of f_spring = c (z0 - z) (approximate float)
  approx_epsilon: 0.01       # m, the set height follows beyond this band
  share_warn_below: 0.05     # conditioning of the statics share: keep the last good share, warn
  share_hold_below: 0.001    # conditioning below which float goes to hold
  stale_brake_after: 0.5     # s of stale telemetry before hold gives way to brake
  keep_on_missed_reply: true # a missed reply inside the link's stale tier (3 ticks) sends nothing:
                             # the firmware keeps the last command (false: hold at once, as before)
  release_ticks: 20          # ticks for the brakes to report released after a request
  task_max_load: 15.0        # N: impedance and motion refused with more than this on the wrist
                             # (they support the arm's own weight, not a payload's)
  boundary_hold_after: 3.0   # s leaning on the workspace boundary in float (>= the force below): hold
  boundary_hold_force: 1.0   # N of f_rest counted as leaning (1 mm into the band at 1000 N/m)
  weight_sensing: 1.8        # N: the start-up weight check allows mass_tolerance of the share + this
  weight_friction: 1.0       # N + this friction band (the start-up stroke measures it when it runs)
  weight_indeterminate: 3.0  # N + this over three grasps: the springs share the load by compliance
  impedance:
    stiffness: [300.0, 300.0, 300.0]   # N/m
    damping: [30.0, 30.0, 30.0]        # N s/m
    max_force: 40.0                    # N
  motion:
    kp: [400.0, 400.0, 400.0]          # 1/s^2
    kd: [40.0, 40.0, 40.0]             # 1/s
    max_force: 60.0                    # N
  speed:                     # monitored speed, the constraint stack (src/omnid/safety/constraints.py)
    enabled: true            # float and approximate float damp the payload near the limit
    max_speed: 0.25          # m/s, the payload's (ISO 10218-1's reduced speed for hand guiding)
    onset: 0.6               # fraction of max_speed where the damping starts
    max_energy: 0.0          # J, kinetic energy bound (0: 1/2 m max_speed^2 of the payload)
    stop_margin: 0.2         # fraction over max_speed that is a stop once it lasts stop_after
    stop_after: 0.1          # s over that bound, not coming down: a stop (held)
    damping_share: 1.0       # fraction of the arm's force headroom the damping may spend
    damping_rate: 15.0       # 1/s: the damping at most this per kg the robot carries (a stable loop)
  oscillation:               # the oscillation observer (src/omnid/safety/guards.py)
    enabled: true            # a sustained swing of the wrist is a stop (held)
    min_amplitude: 0.01      # m/s at each half-period's peak
    f_min: 0.3               # Hz
    f_max: 50.0              # Hz
    periods: 3               # full periods in a row
    regularity: 0.3          # each half-period within this fraction of the run's median
  drift:                     # the drift guard (src/omnid/safety/drift.py), float modes
    enabled: true            # a slow steady creep with the wrist force as modelled is a stop
    min_speed: 0.003         # m/s at the grasp: slower is at rest (the friction's deadband)
    max_speed: 0.05          # m/s: faster is someone guiding it
    max_accel: 0.05          # m/s^2 over 0.2 s
    max_turn: 45.0           # deg from the creep's first direction
    keep: 0.8                # never slower than this fraction of its first speed (not coasting)
    force_tolerance: 3.0     # N between the springs' force and the one commanded
    persist: 3.0             # s of all of it without a break
    settle: 0.5              # s in hold before the held springs' load is read as the error
  spin:                      # the spin guard (src/omnid/safety/spin.py), float modes
    enabled: true            # the base turning the payload (leading it, not following) is a stop
    min_rate: 0.0087         # rad/s (0.5 deg/s): the payload turns at least this, over the ground
    min_lead: 0.0349         # rad/s (2 deg/s): the base turns faster than it, its way, by this
    persist: 1.5             # s of both without a break
    keep: 0.8                # never slower than this fraction of its fastest since (not slowing)
    smoothing: 0.3           # s, the rates' low-pass time constant
  settle:                    # the float's vertical settle damping (src/omnid/control/settle.py)
    enabled: true            # a payload let go moving up or down comes to rest (not the paper's law)
    rate_low: 0.5            # 1/s per kg carried while guided: 0.95 N for 19 kg lifted at 0.1 m/s
    rate_high: 10.0          # 1/s per kg carried once let go (fast, and slowing as a coast does)
    accel_filter: 0.03       # s, time constant of the acceleration estimate
    rest_speed: 0.002        # m/s, slower is at rest (the high damping ends)
    trigger_speed: 0.12      # m/s: the high damping only for a payload let go this fast

recenter:
  # The mobile base's recentering PD law on the wrist offset (x, y, alpha_z).
  kp_xy: 1.5                 # 1/s
  kd_xy: 0.1                 # s
  kp_yaw: 1.0                # 1/s
  kd_yaw: 0.05               # s
  derivative_time_constant: 0.05  # s
  dead_zone_radius: 0.005    # m
  dead_zone_yaw: 0.0174533   # rad (1 deg)
  v_max: 0.5                 # m/s
  omega_max: 1.0             # rad/s
  a_max: 1.0                 # m/s^2
  alpha_max: 2.0             # rad/s^2
  feedforward: 0.0           # fraction of the wrist's ground velocity added (lag (1-ff) v/kp_xy)
  feedforward_lead_only: true  # ... only while the wrist leads the base (none once it overshot)
  # The rest targets (a departure from the paper's law; rest_speed 0, the schema's default and
  # so every bag recorded before them, is the paper's): once the wrist has been still, over the
  # ground or against the base, for rest_time, the base recenters on where the wrist then was,
  # fixed in the world, until the wrist is rest_release (rest_release_yaw) from it.  Without them
  # a base whose joints' friction carries the weightless payload along never closes its offset
  # and creeps on (measured: 5 mm/s after a push and release).
  rest_speed: 0.01           # m/s
  rest_yaw_rate: 0.02        # rad/s
  rest_time: 0.3             # s
  rest_release: 0.003        # m
  rest_release_yaw: 0.035    # rad (2 deg)
  rest_relative: true        # also on a wrist still against a moving base (see omnid.control.recenter)
  # At rest the base stays put unless the wrist is this far off (0: it closes on the target down
  # to the dead zone, and in doing so drags the weightless payload along through the joints'
  # friction: measured 51.8 mm and 4.7 deg after pvc_release's hands let go, every robot held)
  rest_radius: 0.03          # m
  rest_radius_yaw: 0.0872665 # rad (5 deg)
  # The yaw channel keeps the gimbal yaw the base was docked with (taken when the arm turns
  # compliant) instead of turning the base to alpha_z = 0 under the floating payload (false,
  # the schema's default, is the paper's law): measured on omnid.sim.random_payload, bases
  # docked up to 180 deg off their wrists turned at omega_max and dragged the weightless payload
  # 0.4-1.0 m away through the joints' friction.
  keep_start_yaw: true

base_trajectory:
  # The mobile base's trajectory tracking on odometry: feed-forward plus feedback.
  kp_xy: 1.0                 # 1/s
  kp_yaw: 1.0                # 1/s
  v_max: 0.5                 # m/s
  omega_max: 1.0             # rad/s
  a_max: 1.0                 # m/s^2
  alpha_max: 2.0             # rad/s^2
  position_tolerance: 0.01   # m, "done" within this
  yaw_tolerance: 0.02        # rad
