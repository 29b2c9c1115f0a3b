"""Firmware emulators of the Delta and mobile-base controllers (docs/protocol.md).

``core`` is the shared protocol machinery (framing, identity, sequence numbers, watchdog),
``delta`` and ``base`` the two controllers, ``plants`` the mechanics they drive, ``faults`` the
link faults a test can inject and ``runner`` the thread that serves a device on a pty in real
time.  The devices themselves are pure and deterministic: time advances only by explicit ticks.
"""
