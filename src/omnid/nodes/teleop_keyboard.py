"""teleop_keyboard: the package's keyboard teleop for placing a robot's base (Debian 12 has no
teleop_twist_keyboard).

Reads keys from its terminal (raw mode; the keys of omnid.tools.teleop_keys) and publishes
geometry_msgs/Twist on ``base/teleop`` (in the robot's namespace: base_node's teleop path) at
``~rate`` Hz while a key's twist lasts, one zero twist when it ends, then nothing.  With stdin not
a terminal (a pipe) it reads the same keys from it, a character at a time (for scripts and
tests); at the pipe's end it stops the base and exits.

The base refuses the twists while its arm floats a payload or carries more than
control.task_max_load, and stops 0.5 s after the last one.  Run it from a terminal: ``roslaunch
omnid teleop.launch robot:=omnid2`` or ``ROS_NAMESPACE=omnid2 rosrun omnid teleop_keyboard``.

:ROS Parameters:
    ``~speed`` (0.1): m/s of a linear key's twist
    ``~turn`` (0.3): rad/s of a turning key's twist
    ``~hold`` (0.6): s a key's twist lasts without a repeat
    ``~rate`` (10.0): Hz the twist is published at while a key's twist lasts
    A value out of its range is one fatal line naming it (omnid.nodes.teleop_params).
"""
import os
import select
import sys
import time

import rospy
from geometry_msgs.msg import Twist

from omnid.nodes.common import start_node
from omnid.nodes.teleop_params import TeleopParams
from omnid.tools.teleop_keys import HELP, KeyTeleop, split_keys


def main() -> None:
    p = start_node("teleop_keyboard", TeleopParams, robot_tree=False, link_threads=False)
    keys = KeyTeleop(speed=float(p.speed), turn=float(p.turn), hold=float(p.hold))
    period = 1.0 / float(p.rate)
    pub = rospy.Publisher("base/teleop", Twist, queue_size=1)
    fd = sys.stdin.fileno()
    tty = os.isatty(fd)
    saved = None
    if tty:
        import termios
        import tty as ttymod
        saved = termios.tcgetattr(fd)
        ttymod.setraw(fd)
    sys.stderr.write(HELP.replace("\n", "\r\n") + "\r\n")
    rospy.loginfo("teleop: publishing on %s", rospy.resolve_name("base/teleop"))
    if not tty:  # a script's keys would be lost before base_node subscribes: wait for it
        deadline = time.monotonic() + 5.0
        while pub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.02)  # (bounded: 5 s, then the keys go out to whoever listens)
    ended = False
    try:
        next_t = time.monotonic()
        while not rospy.is_shutdown():
            now = time.monotonic()
            ready, _, _ = select.select([fd], [], [], max(0.0, next_t - now))
            if ready:
                data = os.read(fd, 64).decode("utf-8", "replace")
                if not data:  # the pipe's end: stop the base, then leave
                    keys.key(time.monotonic(), " ")
                    ended = True
                for k in split_keys(data):
                    said = keys.key(time.monotonic(), k)
                    if said == "quit":
                        keys.key(time.monotonic(), " ")
                        ended = True
                        break
                    if said:
                        sys.stderr.write(said + "\r\n")
            now = time.monotonic()
            if now >= next_t or ended:
                twist = keys.due(now)
                if twist is not None:
                    msg = Twist()
                    msg.linear.x, msg.linear.y, msg.angular.z = twist
                    pub.publish(msg)
                next_t = now + period
            if ended and keys.due(time.monotonic()) is None:
                time.sleep(0.2)  # the last zero twist on its way before the node's sockets close
                break
    finally:
        if saved is not None:
            import termios
            termios.tcsetattr(fd, termios.TCSADRAIN, saved)
