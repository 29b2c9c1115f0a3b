"""The RS-485 link to the Delta and base controllers: framing, messages, the serial port.

Knows bytes and time-outs, nothing about control (docs/protocol.md is the contract).
"""
