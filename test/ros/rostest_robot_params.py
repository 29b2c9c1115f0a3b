#!/usr/bin/env python3
"""rostest: the robot_params node publishes Table I's derived values from config/omnid.yaml."""
import time
import unittest

import rospy
import rostest

PARAM = "/omnid1/robot_params/derived"


class RobotParamsTest(unittest.TestCase):
    def test_derived_params_match_table_one(self):
        deadline = time.monotonic() + 30.0
        while not rospy.has_param(PARAM):
            self.assertLess(time.monotonic(), deadline, "no %s within 30 s" % PARAM)
            time.sleep(0.05)  # polling the parameter server; bounded by the deadline above
        derived = rospy.get_param(PARAM)
        kxx, kyy, kzz = derived["stiffness_home_N_per_m"]
        self.assertAlmostEqual(kxx / 1396.0, 1.0, delta=0.04)
        self.assertAlmostEqual(kzz / 1985.0, 1.0, delta=0.04)
        self.assertAlmostEqual(derived["max_force_z_N"] / 90.0, 1.0, delta=0.05)
        self.assertAlmostEqual(derived["home_position_m"][2], 0.420, places=6)


if __name__ == "__main__":
    rospy.init_node("test_robot_params", anonymous=True)
    rostest.rosrun("omnid", "robot_params_derived", RobotParamsTest)
