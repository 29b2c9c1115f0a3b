# omnid4: this robot's own parameters, loaded over config/omnid.yaml by omnid.launch
# (robot:=omnid4).  Any key of config/omnid.yaml may be given here with this robot's value.
devices:
  # The serial numbers its microcontrollers report at the handshake (omnid's delta_node logs
  # the one it finds).  The drivers refuse another device on the port, at the handshake and at
  # every reconnect.  0: not pinned, the first that answers (a warning at start-up).
  delta_serial: 0
  base_serial: 0
