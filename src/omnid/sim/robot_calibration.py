"""A simulated robot calibration: the Delta node's routine on one emulated Omnid, recorded.

``run(spec, bag=None) -> metrics`` (the ``robot_calibration`` scenario, config/scenarios/
robot_calibration.yaml).  The host side is what the Delta node runs: the routine
(omnid.driver.robot_calibration) stepped at 100 Hz on telemetry decoded from the emulated
firmware's bytes, its commands encoded back.  The operator is simulated: when the routine asks,
after ``operator_delay`` s it fits or removes the home jig and hangs the masses.

The robot differs from its nominal model by the profile's plant errors (config/sim/
paper_plant.yaml, robot ``robot``): each spring's true k = k_nom / (1 + gain) and true zero
bias / k_nom rad off the firmware's, the arm's masses, and the wrist friction (the arm's joint
friction, lumped at the wrist); plus what only a calibration finds, from the spec: each proximal
encoder's mount offset (``encoder_offset_mrad``) and the gimbal encoders' (``gimbal_offset_ticks``).
In the jig the firmware's plant is the blocked joints at home (``jig_fitted: false``: the
operator forgot it, and the arm is free from the start); out of it, the team physics with
the arm alone and the hung mass at the gimbal centre.

The metrics carry the truth to compare the calibration with: ``true`` (per joint k, spring zero
in counts of the raw (actuator - proximal) reading, proximal encoder zero in ticks, gimbal zero).
"""
import math
import os
from typing import Dict, List, Optional

import yaml

from omnid.config import default_config_dir, default_robot_file, load_robot_config
from omnid.driver.robot_calibration import CalibrationRoutine, RoutineConfig
from omnid.link.codec import CobsCrcCodec
from omnid.link.messages import DeltaMode, DeltaPoll, DeltaTelemetry
from omnid.sim import plant_errors
from omnid.sim.batch import build_team
from omnid.sim.firmware.delta import DELTA_ADDRESS, DeltaFirmware
from omnid.sim.firmware.plants import BlockedJoints
from omnid.sim.team import TICKS_PER_CONTROL, ArmPlant
from omnid.yamlfile import read

ROBOT = "omnid1"


def run(spec: dict, bag: Optional[str] = None) -> Dict[str, object]:
    cfg = load_robot_config()
    profile = plant_errors.load(os.path.join(default_config_dir(),
                                             spec.get("plant", "sim/paper_plant.yaml")))
    e = profile.robot(int(spec.get("robot", 0)))
    errors = plant_errors.PlantErrors((e,), profile.com_error, profile.base_lag, profile.seed)
    team = build_team(cfg, None, errors)  # its physics: the arm alone, at home
    physics = team.physics
    bits = cfg.sea.encoder_bits
    counts_per_rad = float(1 << bits) / (2.0 * math.pi)
    offsets = [int(round(1e-3 * float(v) * counts_per_rad)) % (1 << bits)
               for v in spec.get("encoder_offset_mrad", (0.0, 0.0, 0.0))]
    goffsets = [int(v) % (1 << cfg.gimbal_encoder_bits)
                for v in spec.get("gimbal_offset_ticks", (0, 0, 0))]
    home = cfg.delta.home_theta
    jig = BlockedJoints((home,) * 3)
    in_jig = bool(spec.get("jig_fitted", True))  # False: the operator forgets the jig
    fw = DeltaFirmware(plant=jig if in_jig else ArmPlant(physics, 0), params=cfg.sea, proximal_zero=offsets, actuator_zero=offsets,
                       gimbal_zero=goffsets, gimbal_bits=cfg.gimbal_encoder_bits,
                       spring_gain_error=e.torque_gain_error, spring_bias=e.torque_bias,
                       motor_friction=float(spec.get("motor_friction_Nm", 0.03)))
    routine_cfg = RoutineConfig(**spec.get("routine", {}))
    routine = CalibrationRoutine(routine_cfg, 100.0, bits, cfg.sea.torque_limit,
                                 cfg.sea.stiffness)
    codec = CobsCrcCodec()
    decoder = codec.decoder()
    recorder = None
    if bag is not None:
        from omnid.bag.record import BagRecorder
        recorder = BagRecorder(bag, [ROBOT])
        tree = read(default_robot_file())
        tree["name"] = ROBOT
        recorder.config(0.0, yaml.safe_dump({"scenario": "robot_calibration", "spec": spec,
                                             "robot": tree}))
    delay = int(round(float(spec.get("operator_delay", 0.3)) * 100))
    waited = 0
    hung = start = 0.0
    ramp = int(round(float(spec.get("hang_time", 1.0)) * 100))
    tick = fw_tick = seq = 0
    limit = int(float(spec.get("max_duration", 120.0)) * 100)
    modes = []  # type: List[int]
    last = None  # type: Optional[DeltaTelemetry]
    try:
        while not routine.finished and tick < limit:
            tick += 1
            t = tick / 100.0
            reply = fw.receive(codec.encode(DELTA_ADDRESS, seq, DeltaPoll()), fw_tick)
            seq = (seq + 1) & 0xFFFF
            replies = [p.message for p in decoder.feed(reply)
                       if isinstance(p.message, DeltaTelemetry)]
            telemetry = replies[-1] if replies else None
            if telemetry is not None:
                last = telemetry
            cmd, step = routine.step(tick, telemetry)
            fw.receive(codec.encode(DELTA_ADDRESS, seq, cmd), fw_tick)
            modes.append(int(cmd.mode))
            if recorder is not None:
                if telemetry is not None:
                    recorder.raw_telemetry_of(t, ROBOT, telemetry, tick)
                recorder.command(t, ROBOT, DeltaMode(cmd.mode).name.lower(), cmd.torques,
                                 bool(cmd.flags), (0.0, 0.0, 0.0), "calibration", seq, tick)
                recorder.calibration_step(t, ROBOT, step)
            seq = (seq + 1) & 0xFFFF
            if routine.waiting:  # the operator
                waited += 1
                stage, load = routine.current()
                if stage == "load" and in_jig and waited >= delay:
                    fw.plant = ArmPlant(physics, 0)  # the jig away: the arm on its springs
                    in_jig = False
                if waited >= delay and stage == "load" and hung != load:
                    # the mass changed gently, over ramp ticks (lowered onto the hanger)
                    step_kg = (load - start) / ramp if ramp > 0 else load - hung
                    if abs(load - hung) <= abs(step_kg) + 1e-12:
                        physics.add_mass(load - hung)
                        hung = load
                    else:
                        physics.add_mass(step_kg)
                        hung += step_kg
                elif waited >= delay:
                    start = hung
                    routine.proceed()
                    waited = 0
            else:
                start = hung
            for _ in range(TICKS_PER_CONTROL):
                fw_tick += 1
                fw.advance_to(fw_tick)
                if not in_jig:
                    physics.step()
    finally:
        if recorder is not None:
            recorder.close()
    gain, bias = e.torque_gain_error, e.torque_bias
    k_true = [cfg.sea.stiffness / (1.0 + g) for g in gain]
    zero_rad = [b / cfg.sea.stiffness for b in bias]
    home_counts = int(round(home * counts_per_rad))
    return {
        "scenario": "robot_calibration", "finished": routine.state, "reason": routine.reason,
        "ticks": tick, "virtual_time_s": tick / 100.0, "modes_used": sorted(set(modes)),
        "true": {"stiffness": k_true,
                 "spring_zero_counts": [z * counts_per_rad for z in zero_rad],
                 "spring_zero_rad": zero_rad,
                 "proximal_zero": [o % (1 << bits) for o in offsets],
                 "home_counts": home_counts,
                 "gimbal_zero": goffsets,
                 "stiction_N": e.stiction,
                 "motor_friction_Nm": float(spec.get("motor_friction_Nm", 0.03))},
        "robot": ROBOT,
        # the last reply and the springs' true torques then (the last mass held still): what a
        # calibrated reading of that reply should give
        "final_telemetry": None if last is None else {
            "proximal_ticks": list(last.proximal_ticks), "actuator_ticks":
            list(last.actuator_ticks), "gimbal_ticks": list(last.gimbal_ticks)},
        "final_true_torques_Nm": [] if in_jig else [
            float(v) for v in physics.true_torques(physics.robots[0])]}
