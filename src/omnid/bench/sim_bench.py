"""Batch real-time factor of the team simulator (``sim_real_time_factor``), and its scaling.

``pvc_float`` (three Omnids, the rigid PVC assembly, float mode with the human move) in virtual
time on one core: virtual seconds simulated per wall-clock second.  The same scenario is then run
on a ring-shaped payload of the same mass held by 3, 6 and 12 robots, for how the cost grows.
"""
import math
import os
import tempfile

import yaml

from omnid.bench.runner import Results, Timing, register


def _ring_payload(path: str, robots: int, radius: float = 0.9) -> None:
    grasps = [{"position": [radius * math.cos(2 * math.pi * i / robots),
                            radius * math.sin(2 * math.pi * i / robots), 0.0]}
              for i in range(robots)]
    with open(path, "w") as f:
        yaml.safe_dump({"name": "ring%d" % robots, "mass": 15.6, "com": [0.0, 0.0, 0.0],
                        "inertia": [4.0, 0, 0, 0, 4.0, 0, 0, 0, 8.0], "grasps": grasps}, f)


@register({"sim_real_time_factor": "x", "sim_real_time_factor_3": "x",
           "sim_real_time_factor_6": "x", "sim_real_time_factor_12": "x"})
def sim_real_time_factor(timing: Timing) -> Results:
    from omnid.sim.scenarios import run_scenario

    quick = timing.batches < 50
    main = run_scenario("pvc_float", duration=0.1 if quick else None)
    out = {"sim_real_time_factor": {"value": main["real_time_factor"], "unit": "x",
                                    "virtual_s": main["virtual_time_s"], "robots": 3}}
    if quick:  # one short run only: checks the benchmark runs, measures nothing worth reading
        for n in (3, 6, 12):
            out["sim_real_time_factor_%d" % n] = dict(out["sim_real_time_factor"], quick=True)
        return out
    with tempfile.TemporaryDirectory(prefix="omnid-bench-") as tmp:
        for n in (3, 6, 12):
            path = os.path.join(tmp, "ring%d.yaml" % n)
            _ring_payload(path, n)
            m = run_scenario("pvc_float", duration=0.2 if quick else 2.0, payload=path)
            out["sim_real_time_factor_%d" % n] = {"value": m["real_time_factor"], "unit": "x",
                                                  "virtual_s": m["virtual_time_s"], "robots": n}
    return out
