# A retune of one controller's live-tunable gains (dynamic_reconfigure; omnid.control.gains),
# applied in the link thread before control tick `tick`, so a replay applies the same changes at
# the same tick.  A refused retune is recorded too (it changed nothing).
std_msgs/Header header
string controller            # "arm" (delta_node) or "recenter" (base_node)
uint32 tick                  # the control tick it was applied before
string changes_json          # the changes asked for: {"name": value}, SI units
bool accepted
string reason                # why it was refused ('' when accepted)
string gains_json            # every tunable gain of the controller in force after it
