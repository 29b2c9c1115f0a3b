"""Shared test set-up: deterministic property tests (fixed seed, no deadline) everywhere."""
import os
import sys

from hypothesis import HealthCheck, settings

# Run the tests against the source tree, whichever Python runs them; the test directory itself
# too, for the helpers the test modules share (support.py).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

def pytest_configure(config):
    config.addinivalue_line("markers", "ros_python: needs the ROS Python's own modules (rosbag); "
                                       "run under the ROS Python, deselected in the Python 3.8 run")
    config.addinivalue_line("markers", "readme: re-measures docs/results.md's numbers; run under "
                                       "the ROS Python only (deselected in the Python 3.8 run)")
    config.addinivalue_line("markers", "firmware: the C device library (firmware/) against the "
                                       "host, built with make; run under the ROS Python only "
                                       "(deselected in the Python 3.8 run)")


settings.register_profile(
    "ci",
    derandomize=True,
    deadline=None,
    max_examples=200,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
