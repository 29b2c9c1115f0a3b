"""The drivers' pure cores: what the Delta and base nodes run inside their link's control tick.

omnid.driver.arm.ArmDriver and omnid.driver.base.BaseDriver are the command functions of
omnid.link.poller.DevicePoller: telemetry in, controller, command out, in the tick itself (no
topic hop).  They never import rospy, so the batch simulator, the replay and the nodes run the
same code; the nodes (omnid.nodes) only publish what the drivers record.
"""
