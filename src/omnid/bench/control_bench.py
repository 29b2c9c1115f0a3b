"""One float-mode control tick for one robot (``control_tick_us``).

The tick measured is ArmController.step in float mode after its start-up: forward kinematics,
the Jacobian products, the arm's gravity force, this robot's statics share from its gimbal angles,
boundary repulsion, tau = J^T f, the safety layer and the bumpless ramp.  The robot is one of three
carrying the paper's 15.6 kg PVC assembly, its wrist 3 cm off home and the payload tilted.
"""
import math

import numpy as np

from omnid.bench.runner import Results, Timing, distribution, register, time_per_op, timed
from omnid.config import load_robot_config
from omnid.control.arm import ArmKinematics
from omnid.control.arm_controller import ArmController, Mode
from omnid.control.types import ArmMeasurement
from omnid.model.delta import inverse_kinematics
from omnid.model.gimbal import gimbal_angles, rotation_from_rpy
from omnid.model.payload import Body, Grasp, Payload, payload_shares


def _controller():
    cfg = load_robot_config()
    kin = ArmKinematics(cfg.delta, cfg.masses)
    payload = Payload("pvc", (Body(15.6, (0.05, 0.0, -0.02)),),
                      (Grasp((0.9, 0.0, 0.0)), Grasp((-0.45, 0.75, 0.0)), Grasp((-0.45, -0.75, 0.0))))
    R = rotation_from_rpy(0.05, -0.04, 0.3)
    alpha = gimbal_angles(R)
    load = payload_shares(payload, R).forces[0]
    theta = inverse_kinematics(cfg.delta, cfg.delta.home_position + [0.02, -0.01, 0.02])
    snap = kin.evaluate([float(v) for v in theta])
    tau = np.asarray(snap.joint_torques([float(v) for v in np.add(kin.f_manip(snap), load)]))
    ctl = ArmController(kin, cfg.control, payload, 0)

    def measurement(t):
        return ArmMeasurement(t, theta, theta + tau / cfg.sea.stiffness, alpha, tau)

    ctl.step(measurement(0.0))
    ctl.request(Mode.FLOAT)
    t = 0.0
    for _ in range(200):
        t += 0.01
        ctl.step(measurement(t))
    if ctl.mode is not Mode.FLOAT:
        raise RuntimeError("control bench: float mode did not start: %s" % ctl.reason)
    return ctl, measurement(t + 0.01)


@register({"control_tick_us": "us"})
def control_tick(timing: Timing) -> Results:
    ctl, m = _controller()
    op = timed(ctl.step, m)
    cmd = op()
    if not all(math.isfinite(v) for v in cmd.torques):
        raise RuntimeError("control bench: non-finite torques")
    ops = max(1, timing.ops_per_batch // 10)
    return {"control_tick_us": distribution(time_per_op(op, Timing(ops, timing.batches)), "us")}
