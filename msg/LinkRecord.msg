# One control tick's view of a device's RS-485 link (omnid.link.poller.TickReport), so that a bag
# shows when the controllers ran on stale telemetry and when the link was lost.
std_msgs/Header header
string state                 # connecting, ok, stale or lost (omnid.link.poller.LinkState values)
uint32 missed_ticks          # consecutive ticks without fresh telemetry; 0 when this tick's was fresh
uint16 attempts              # polls sent this tick (the first try and the retries)
string error                 # the link's last error, '' when there was none
# What the control tick was given (omnid.link.poller.TickInput): with the raw telemetry of the
# tick (or the last fresh one, on a stale tick) a replay rebuilds the tick's input exactly.
uint32 tick                  # the control tick
float64 tick_time            # s, the link's monotonic clock at the tick's start
bool fresh                   # this tick's telemetry was fresh
float64 telemetry_age        # s, the age of the telemetry the tick used (NaN: none yet)
