# A robot's own stop, told to its team on /team/stop (team coupling: stop/team): every other
# robot's arm holds, its stop latched with source "team" until an explicit resume.
std_msgs/Header header        # stamp: the control tick at which the stop was taken
string robot                  # the robot that stopped (its namespace)
string source                 # what stopped it: estop, service, fault, heartbeat, ...
string reason                 # why, as its <robot>/safety says
