"""Issue 19: no brake from load alone.  The simulated team floats while both cores are busy (two
CPU hogs, and a subscriber deserialising every robot's 100 Hz joint states beside them): for 60 s
no emulated firmware's watchdog (50 ms) trips and every robot keeps floating.  A host that stops
commanding still trips it: omnid2's delta_node killed (SIGKILL), its Delta's watchdog trips
within 60 ms of the last command it received, on the firmware's clock (sim_node's sim/realtime
status on /diagnostics names the device and both times: the wall clock's is longer by what the
emulator's loop fell behind meanwhile).  Needs the built workspace sourced (``make test`` does that)."""
import json
import os
import subprocess
import sys

from test_node_startup import free_port, interrupt

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

CHECK = r'''
import json, os, signal, subprocess, sys, time
import rospy, rosgraph.masterapi
from xmlrpc.client import ServerProxy
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from omnid.msg import DeltaState
LOAD_S = float(sys.argv[1])
rospy.init_node("load_check", anonymous=True)
last, left, sim = {}, [], {}
def state(m, r):
    if r in last and last[r].mode == "float" and m.mode != "float":
        left.append((r, m.mode, m.reason))
    last[r] = m
for r in ("omnid1", "omnid2", "omnid3"):
    rospy.Subscriber("/%s/delta/state" % r, DeltaState, state, callback_args=r)
def diag(m):
    for s in m.status:
        if s.name == "sim/realtime":
            sim.update({kv.key: kv.value for kv in s.values}, message=s.message)
rospy.Subscriber("/diagnostics", DiagnosticArray, diag)
deadline = time.monotonic() + 90.0
while not (len(last) == 3 and all(m.mode == "float" and m.compliant for m in last.values())):
    if time.monotonic() > deadline:
        print(json.dumps({"floating": False}))
        sys.exit(0)
    time.sleep(0.1)  # polling the subscribers' results; bounded by the deadline
hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
joints = [rospy.Subscriber("/%s/joint_states" % r, JointState, lambda m: None)
          for r in ("omnid1", "omnid2", "omnid3")]
left.clear()
trips0 = int(sim.get("watchdog_trips", 0))
time.sleep(LOAD_S)  # the load's duration (a measurement window, not a synchronisation)
for h in hogs:
    h.kill()
    h.wait()
for j in joints:
    j.unregister()
time.sleep(1.5)  # sim/realtime reports once a second: its count after the window
trips = int(sim.get("watchdog_trips", 0)) - trips0
floating = all(m.mode == "float" and m.compliant for m in last.values())
# a host that stops: omnid2's delta_node killed outright
uri = rosgraph.masterapi.Master("/load_check").lookupNode("/omnid2/delta_node")
pid = ServerProxy(uri).getPid("/load_check")[2]
os.kill(pid, signal.SIGKILL)
deadline = time.monotonic() + 10.0
while sim.get("last_trip") != "omnid2/delta" and time.monotonic() < deadline:
    time.sleep(0.1)  # polling the subscriber's result; bounded by the deadline
print(json.dumps({"floating": floating, "left_float": left, "trips_under_load": trips,
                  "last_trip": sim.get("last_trip"),
                  "after_ms": float(sim.get("last_trip_after_command_ms", "nan")),
                  "after_wall_ms": float(sim.get("last_trip_after_command_wall_ms", "nan")),
                  "message": sim.get("message")}))
'''


def test_load_alone_brakes_no_arm_and_a_silent_host_still_trips_the_watchdog(tmp_path):
    port = free_port()
    env = dict(os.environ, ROS_HOME=os.environ.get("ROS_HOME", "/tmp/omnid-ros-home"),
               ROS_MASTER_URI="http://localhost:%d" % port)
    team = subprocess.Popen(["roslaunch", "-p", str(port), "omnid", "team_sim.launch",
                             "link_dir:=%s" % (tmp_path / "links")],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        r = subprocess.run([sys.executable, "-c", CHECK, "60"], env=env, cwd=ROOT,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           universal_newlines=True, timeout=240)
    finally:
        interrupt(team)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert got["floating"] and got["left_float"] == [], got
    assert got["trips_under_load"] == 0, got
    assert got["last_trip"] == "omnid2/delta", got
    # the 50 ms watchdog on the firmware's clock; on the wall clock more by what the emulator's
    # loop fell behind meanwhile (the node's death stalls sim_node's rospy threads: 30-90 ms)
    assert 0.0 < got["after_ms"] <= 60.0, got
    assert got["after_wall_ms"] >= got["after_ms"] - 2.0, got
    assert "omnid2/delta" in got["message"] and "watchdog tripped" in got["message"], got
