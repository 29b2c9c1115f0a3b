"""Issue 19, item 9: ``omnid find-ports`` says which Omnid controller answers on which port (a
broadcast identify: any address answers), names a port another process holds and one with
nobody on it, and writes the udev rule for a USB adapter that answered."""
import os

from omnid.link.find_ports import find, probe, udev_rule
from omnid.link.messages import DeviceKind
from omnid.link.serial_link import LinkConfig, SerialLink
from omnid.sim.firmware.runner import BaseEmulator, DeltaEmulator


def test_each_emulated_controller_is_found_with_its_kind_and_serial(tmp_path):
    delta, base = str(tmp_path / "delta"), str(tmp_path / "base")
    with DeltaEmulator(delta, serial_number=41), BaseEmulator(base, serial_number=42):
        got = {p["port"]: p for p in find([delta, base, str(tmp_path / "absent")])}
        assert got[delta]["found"] == "delta controller, protocol 1, firmware 1.0, serial 41"
        assert (got[delta]["kind"], got[delta]["serial"]) == (int(DeviceKind.DELTA), 41)
        assert got[base]["found"].startswith("base controller") and got[base]["serial"] == 42
        assert "udev" not in got[delta]  # a pty: no adapter to name
        assert "cannot open" in got[str(tmp_path / "absent")]["error"]
        # a port the driver holds: its holder named, the driver's link untouched
        owner = SerialLink(LinkConfig(port=delta, address=0x10, kind=DeviceKind.DELTA))
        owner.open()
        try:
            err = probe(delta)["error"]
            assert "held by another process" in err, err  # (its pid: when not this process)
        finally:
            owner.close()


def test_a_port_with_nobody_on_it_says_so(tmp_path):
    master, slave = os.openpty()  # a tty that never answers
    try:
        err = probe(os.ttyname(slave), timeout=0.02)["error"]
        assert err.endswith("no Omnid controller answered a broadcast identify within 20 ms "
                            "(3 attempts)"), err
    finally:
        os.close(master)
        os.close(slave)


def test_the_udev_rule_names_each_adapter_by_what_answered_on_it():
    found = {"found": "delta controller, protocol 1, firmware 1.0, serial 7", "kind": 1,
             "vid": 0x0403, "pid": 0x6001, "usb_serial": "A10K3Z"}
    found["kind"] = int(DeviceKind.DELTA)
    assert udev_rule(found) == (
        'SUBSYSTEM=="tty", ATTRS{idVendor}=="0403", ATTRS{idProduct}=="6001", '
        'ATTRS{serial}=="A10K3Z", SYMLINK+="omnid_delta", MODE="0660", GROUP="dialout"  '
        '# delta controller, protocol 1, firmware 1.0, serial 7')
    found["kind"] = int(DeviceKind.BASE)
    assert 'SYMLINK+="omnid_base"' in udev_rule(found)
    assert udev_rule(dict(found, usb_serial=None)) is None  # no serial: no stable rule
    assert udev_rule({"error": "x"}) is None
