"""The one parameter schema: robot and payload files -> frozen, validated config objects.

Nodes pass the dict they read from rosparam, tools the YAML file; both go through the same
functions, so a bad value is the same one-line error naming the key wherever it is found:

    config/omnid.yaml: delta.distal_length: expected a positive number, got -0.368

Every value is SI (m, kg, N, Nm/rad) and every angle radians; see config/omnid.yaml for the
meaning of each key.
"""
import dataclasses
import math
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Tuple, cast

from omnid import yamlfile
from omnid.control.arm_config import ArmControlConfig
from omnid.control.base_trajectory import BaseTrajectoryConfig
from omnid.control.recenter import RecenterConfig
from omnid.errors import OmnidError
from omnid.link.messages import DeltaCalibration
from omnid.model.delta import DeltaGeometry, KinematicsError, gimbal_offset_from_home
from omnid.model.dynamics import ArmMasses
from omnid.model.mecanum import MecanumGeometry
from omnid.model.payload import SOLID_SIZE_MAX, Body, Grasp, Hinge, Payload, Solid
from omnid.model.sea import GIMBAL_ENCODER_BITS, RATED_TORQUE, SeaParameters
from omnid.safety.stop import StopConfig

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
"""The package root when running from the source tree (config/ lives there)."""


class ConfigError(OmnidError):
    """A parameter file or rosparam tree with a missing, mistyped or out-of-range value."""


def default_config_dir() -> str:
    """config/ of the source tree, or of the installed package share directory."""
    here = os.path.join(PACKAGE_DIR, "config")
    if os.path.isdir(here):
        return here
    try:  # installed: resolve through catkin/rospkg without importing rospy
        import rospkg  # type: ignore
        return os.path.join(rospkg.RosPack().get_path("omnid"), "config")
    except Exception:  # noqa: BLE001 - any failure means "not found"; say where we looked
        raise ConfigError("config directory: expected %s or the installed omnid package, found "
                          "neither" % here)


SCHEMA_KEYS = ("name", "devices", "delta", "sea", "gimbal", "masses", "base", "safety",
               "control", "recenter", "base_trajectory", "calibration", "stop")
"""The top-level sections of a robot tree (config/omnid.yaml, a node's private parameters)."""


def default_robot_file() -> str:
    return os.path.join(default_config_dir(), "omnid.yaml")


def _short(v: Any) -> Any:
    """A value for an error message: a long text or a huge integer cut to one short line."""
    if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 64:
        return "<an integer of %d bits>" % v.bit_length()
    text = repr(v)
    return v if len(text) <= 80 and "\n" not in text else " ".join(text.split())[:77] + "..."


class _Section:
    """A mapping being read, which knows its dotted path and the file it came from."""

    def __init__(self, data: Any, path: str, source: str) -> None:
        self.source = source
        self.path = path
        if not isinstance(data, Mapping):
            raise self.error("", "expected a mapping, got %s" % type(data).__name__)
        self.data = data

    def key(self, name: str) -> str:
        return "%s.%s" % (self.path, name) if self.path else name

    def error(self, name: str, what: str) -> ConfigError:
        key = self.key(name) if name else (self.path or "<top>")
        return ConfigError("%s: %s: %s" % (self.source, key, what))

    def section(self, name: str, required: bool = True) -> "_Section":
        if name not in self.data:
            if required:
                raise self.error(name, "missing")
            return _Section({}, self.key(name), self.source)
        return _Section(self.data[name], self.key(name), self.source)

    def number(self, name: str, default: Optional[float] = None, positive: bool = False,
               non_negative: bool = False, low: Optional[float] = None,
               high: Optional[float] = None) -> float:
        if name not in self.data:
            if default is None:
                raise self.error(name, "missing")
            return float(default)
        v = self.data[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(name, "expected a number, got %r" % (_short(v),))
        try:
            v = float(v)
        except OverflowError:  # an integer past a double's range (repr would be huge too)
            raise self.error(name, "expected a finite number, got an integer of %d bits"
                             % v.bit_length())
        if not math.isfinite(v):
            raise self.error(name, "expected a finite number, got %r" % (v,))
        if positive and v <= 0:
            raise self.error(name, "expected a positive number, got %r" % (v,))
        if non_negative and v < 0:
            raise self.error(name, "expected a non-negative number, got %r" % (v,))
        if low is not None and v < low or high is not None and v > high:
            bound = ("within [%r, %r]" % (low, high) if low is not None and high is not None
                     else "at least %r" % low if low is not None else "at most %r" % high)
            raise self.error(name, "expected %s, got %r" % (bound, v))
        return v

    def integer(self, name: str, default: Optional[int] = None, low: int = 1,
                high: int = 2 ** 31) -> int:
        if name not in self.data:
            if default is None:
                raise self.error(name, "missing")
            return int(default)
        v = self.data[name]
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(name, "expected an integer, got %r" % (_short(v),))
        if not low <= v <= high:
            raise self.error(name, "expected an integer within [%d, %d], got %r"
                             % (low, high, _short(v)))
        return v

    def vector(self, name: str, length: int = 3, default: Optional[Tuple[float, ...]] = None,
               limit: Optional[float] = None, unit: str = "") -> Tuple[float, ...]:
        if name not in self.data:
            if default is None:
                raise self.error(name, "missing")
            return tuple(float(x) for x in default)
        v = self.data[name]
        if not isinstance(v, (list, tuple)) or len(v) != length:
            raise self.error(name, "expected a list of %d numbers, got %r" % (length, _short(v)))
        out = []
        for x in v:
            try:
                ok = not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)
            except OverflowError:  # an integer past a double's range
                ok = False
            if not ok:
                raise self.error(name, "expected a list of %d finite numbers, got %r"
                                 % (length, _short(v)))
            out.append(float(x))
        if limit is not None and any(abs(x) > limit for x in out):
            raise self.error(name, "expected each within +-%g %s (a physical range), got %r"
                             % (limit, unit, _short(v)))
        return tuple(out)

    def vec3(self, name: str, default: Optional[Tuple[float, ...]] = None,
             limit: Optional[float] = None, unit: str = "") -> Tuple[float, float, float]:
        """vector() of length 3, typed as the 3-vector it is."""
        return cast(Tuple[float, float, float], self.vector(name, 3, default, limit, unit))

    def items(self, name: str) -> List["_Section"]:
        if name not in self.data:
            raise self.error(name, "missing")
        v = self.data[name]
        if not isinstance(v, (list, tuple)) or not v:
            raise self.error(name, "expected a non-empty list, got %r" % (_short(v),))
        return [_Section(x, "%s[%d]" % (self.key(name), i), self.source) for i, x in enumerate(v)]

    def unknown_keys(self, known: Tuple[str, ...]) -> None:
        """A misspelt key is an error, not a silently ignored default."""
        for k in self.data:
            if k not in known:
                raise self.error(str(k), "unknown key (expected one of: %s)" % ", ".join(known))


MAGNITUDE_MAX = 1.0e6
"""The physical range of a control, recentering, trajectory or stop value: no gain, time, speed,
force or stiffness of an Omnid's configuration is larger in SI units (the largest shipped is
7500 N/m); the dataclasses' own checks then bound each more tightly where it matters."""
LENGTH_MAX = 2.0
"""m: a link, radius or base dimension of an Omnid (the Delta's longest link is 0.368 m)."""
PART_MASS_MAX = 50.0
"""kg: one moving part of the arm (the platform weighs 0.45 kg)."""
SPRING_MAX = 1000.0
"""Nm/rad: a series-elastic spring's k (the Omnid's is 60.1)."""


def dataclass_from_section(cls: Any, sec: _Section) -> Any:
    """Build a frozen config dataclass from a section, field by field, typed by its defaults.

    Missing keys take the dataclass's defaults; numbers, integers, vectors (tuples) and nested
    config dataclasses are read with the section's checks; the dataclass's own validation error
    becomes a ConfigError naming the section.
    """
    names = tuple(f.name for f in dataclasses.fields(cls))
    sec.unknown_keys(names)
    defaults = cls()
    kwargs = {}
    for name in names:
        if name not in sec.data:
            continue
        default = getattr(defaults, name)
        if dataclasses.is_dataclass(default):
            kwargs[name] = dataclass_from_section(type(default), sec.section(name))
        elif isinstance(default, bool):
            v = sec.data[name]
            if not isinstance(v, bool):
                raise sec.error(name, "expected true or false, got %r" % (v,))
            kwargs[name] = v
        elif isinstance(default, int):
            kwargs[name] = sec.integer(name, low=0)
        elif isinstance(default, tuple):
            kwargs[name] = sec.vector(name, len(default), limit=MAGNITUDE_MAX)
        else:
            kwargs[name] = sec.number(name, low=-MAGNITUDE_MAX, high=MAGNITUDE_MAX)
    try:
        return cls(**kwargs)
    except OmnidError as e:
        raise ConfigError("%s: %s: %s" % (sec.source, sec.path or "<top>", e))


@dataclass(frozen=True)
class SafetyBounds:
    """Upper bounds of the paper's safety conditions on passive stiffness.

    max_wrist_stiffness: N/m, largest eigenvalue of any K_i; max_payload_stiffness: N/m, of the
    translational block of the payload's K; max_payload_rotational_stiffness: Nm/rad.
    """

    max_wrist_stiffness: float
    max_payload_stiffness: float
    max_payload_rotational_stiffness: float


@dataclass(frozen=True)
class DeviceIds:
    """The serial numbers of the robot's two microcontrollers (its robot directory's robot.yaml,
    ``devices``): the drivers refuse, at the handshake and at every reconnect, a device with
    another.  0: the first device of the kind that answers (not pinned)."""

    delta_serial: int = 0
    base_serial: int = 0


@dataclass(frozen=True)
class RobotConfig:
    """Everything the model needs to know about one Omnid."""

    name: str
    delta: DeltaGeometry
    sea: SeaParameters
    masses: ArmMasses
    base: MecanumGeometry
    gimbal_encoder_bits: int
    safety: SafetyBounds
    home_height: float
    source: str
    control: ArmControlConfig = ArmControlConfig()
    recenter: RecenterConfig = RecenterConfig()
    base_trajectory: BaseTrajectoryConfig = BaseTrajectoryConfig()
    calibration: Optional[DeltaCalibration] = None
    stop: StopConfig = StopConfig()
    devices: DeviceIds = DeviceIds()

    def delta_serial(self) -> int:
        """The Delta the driver pins: devices.delta_serial, else the serial its calibration was
        measured on (robot_config_from_dict refuses the two differing), else 0 (none)."""
        cal = self.calibration
        return self.devices.delta_serial or (cal.serial_number or 0 if cal is not None else 0)

    def delta_calibration(self) -> DeltaCalibration:
        """The arm's encoder zeros and spring constants: its calibration file's (the
        ``calibration`` section), else the nominal ones (zeros 0, every k sea.stiffness)."""
        if self.calibration is not None:
            return self.calibration
        return DeltaCalibration(spring=self.sea, gimbal_bits=self.gimbal_encoder_bits)


CALIBRATION_KEYS = ("robot", "serial", "proximal_zero", "spring_zero", "gimbal_zero", "stiffness",
                    "fit")
STIFFNESS_TOLERANCE = 0.25
"""A calibrated k more than this fraction from sea.stiffness is refused: a broken spring or a
failed fit, not a calibration."""


def _calibration(sec: "_Section", sea: SeaParameters, gimbal_bits: int) -> DeltaCalibration:
    """The ``calibration`` section (a file omnid calibrate robot wrote): raw encoder readings
    (ticks) and each joint's k (Nm/rad)."""
    sec.unknown_keys(CALIBRATION_KEYS)
    modulus = 1 << sea.encoder_bits

    def ticks(name: str, bits: int, signed: bool = False) -> Tuple[int, int, int]:
        v = sec.data.get(name, [0, 0, 0])
        m = 1 << bits
        low, high = (-(m >> 1), (m >> 1) - 1) if signed else (0, m - 1)
        if not isinstance(v, (list, tuple)) or len(v) != 3 or not all(
                isinstance(x, int) and not isinstance(x, bool) and low <= x <= high for x in v):
            raise sec.error(name, "expected 3 integers (encoder counts) within [%d, %d], got %r"
                            % (low, high, v))
        return tuple(int(x) for x in v)  # type: ignore[return-value]

    pz = ticks("proximal_zero", sea.encoder_bits)
    sz = ticks("spring_zero", sea.encoder_bits, signed=True)
    gz = ticks("gimbal_zero", gimbal_bits)
    k = sec.vector("stiffness", default=(sea.stiffness,) * 3)
    for v in k:
        if not abs(v / sea.stiffness - 1.0) <= STIFFNESS_TOLERANCE:
            raise sec.error("stiffness", "expected each within %.0f %% of sea.stiffness (%r "
                            "Nm/rad), got %r" % (100 * STIFFNESS_TOLERANCE, sea.stiffness,
                                                 list(k)))
    if "fit" in sec.data and not isinstance(sec.data["fit"], Mapping):
        raise sec.error("fit", "expected a mapping (the fit's record), got %r"
                        % (sec.data["fit"],))
    az = tuple((p + z) % modulus for p, z in zip(pz, sz))
    serial = sec.integer("serial", low=0, high=SERIAL_MAX) if "serial" in sec.data else None
    return DeltaCalibration(pz, az, gz, sea, gimbal_bits,  # type: ignore[arg-type]
                            None if all(v == sea.stiffness for v in k) else k,  # type: ignore
                            serial)


def _read_yaml(path: str) -> Any:
    try:
        return yamlfile.read(path)  # bounded, UTF-8, no aliases, no deep nesting
    except yamlfile.YamlFileError as e:
        raise ConfigError(str(e))


def merged_tree(a: Any, b: Any) -> Any:
    """``b`` over ``a``, mapping by mapping, as rosparam loads a robot's robot.yaml over
    config/omnid.yaml (the Makefile's and omnid.launch's order)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = dict(a)
        for k, v in b.items():
            out[k] = merged_tree(a.get(k), v)
        return out
    return b


def robot_config_from_dict(data: Any, source: str = "<parameters>") -> RobotConfig:
    """Validate a robot parameter tree (the content of config/omnid.yaml, or rosparam's)."""
    top = _Section(data, "", source)
    top.unknown_keys(SCHEMA_KEYS)
    name = str(top.data.get("name", "omnid"))

    d = top.section("delta")
    d.unknown_keys(("base_radius", "platform_radius", "proximal_length", "distal_length",
                    "joint_min", "joint_max", "home_theta", "home_height", "gimbal_offset",
                    "workspace_radius", "boundary_band"))
    R = d.number("base_radius", positive=True, high=LENGTH_MAX)
    r = d.number("platform_radius", positive=True, high=LENGTH_MAX)
    L = d.number("proximal_length", positive=True, high=LENGTH_MAX)
    l = d.number("distal_length", positive=True, high=LENGTH_MAX)
    jmin = d.number("joint_min", low=-math.pi, high=math.pi)
    jmax = d.number("joint_max", low=-math.pi, high=math.pi)
    home = d.number("home_theta", low=-math.pi, high=math.pi)
    home_height = d.number("home_height", positive=True, high=LENGTH_MAX)
    if r >= R:
        raise d.error("platform_radius", "expected less than base_radius (%r), got %r" % (R, r))
    if jmin >= jmax:
        raise d.error("joint_max", "expected greater than joint_min (%r), got %r" % (jmin, jmax))
    if not jmin <= home <= jmax:
        raise d.error("home_theta", "expected within [joint_min, joint_max], got %r" % home)
    if "gimbal_offset" in d.data:
        offset = d.number("gimbal_offset", low=-LENGTH_MAX, high=LENGTH_MAX)
    else:
        try:
            offset = gimbal_offset_from_home(R, r, L, l, home, home_height)
        except KinematicsError as e:
            raise d.error("home_height", str(e))
    ws = d.number("workspace_radius", positive=True, high=LENGTH_MAX)
    band = d.number("boundary_band", non_negative=True, high=LENGTH_MAX)
    if band >= ws:
        raise d.error("boundary_band", "expected less than workspace_radius (%r), got %r" % (ws, band))
    delta = DeltaGeometry(base_radius=R, platform_radius=r, proximal_length=L, distal_length=l,
                          gimbal_offset=offset, joint_min=jmin, joint_max=jmax, home_theta=home,
                          workspace_radius=ws, boundary_band=band)

    s = top.section("sea")
    s.unknown_keys(("stiffness", "torque_limit", "encoder_bits"))
    sea = SeaParameters(stiffness=s.number("stiffness", positive=True, high=SPRING_MAX),
                        torque_limit=s.number("torque_limit", positive=True, high=RATED_TORQUE),
                        encoder_bits=s.integer("encoder_bits", low=8, high=32))

    gm = top.section("gimbal", required=False)
    gm.unknown_keys(("encoder_bits",))
    gimbal_bits = gm.integer("encoder_bits", default=GIMBAL_ENCODER_BITS, low=8, high=32)

    m = top.section("masses")
    m.unknown_keys(("proximal_mass", "proximal_com_fraction", "proximal_inertia", "distal_mass",
                    "platform_mass", "gimbal_mass"))
    kg = dict(non_negative=True, high=PART_MASS_MAX)  # type: Dict[str, Any]
    masses = ArmMasses(proximal_mass=m.number("proximal_mass", **kg),
                       proximal_com_fraction=m.number("proximal_com_fraction", low=0.0, high=1.0),
                       proximal_inertia=m.number("proximal_inertia", non_negative=True, high=1.0),
                       distal_mass=m.number("distal_mass", **kg),
                       platform_mass=m.number("platform_mass", **kg),
                       gimbal_mass=m.number("gimbal_mass", **kg))

    b = top.section("base")
    b.unknown_keys(("wheel_radius", "half_track", "half_wheelbase", "encoder_ticks_per_rev"))
    m_ = dict(positive=True, high=LENGTH_MAX)  # type: Dict[str, Any]
    base = MecanumGeometry(wheel_radius=b.number("wheel_radius", **m_),
                           half_track=b.number("half_track", **m_),
                           half_wheelbase=b.number("half_wheelbase", **m_),
                           encoder_ticks_per_rev=b.integer("encoder_ticks_per_rev", low=1,
                                                           high=1 << 24))

    sf = top.section("safety")
    sf.unknown_keys(("max_wrist_stiffness", "max_payload_stiffness",
                     "max_payload_rotational_stiffness"))
    safety = SafetyBounds(
        max_wrist_stiffness=sf.number("max_wrist_stiffness", positive=True, high=MAGNITUDE_MAX),
        max_payload_stiffness=sf.number("max_payload_stiffness", positive=True, high=MAGNITUDE_MAX),
        max_payload_rotational_stiffness=sf.number("max_payload_rotational_stiffness",
                                                   positive=True, high=MAGNITUDE_MAX))
    control = dataclass_from_section(ArmControlConfig, top.section("control", required=False))
    if control.limits.torque_limit > sea.torque_limit:
        raise top.error("control.limits.torque_limit", "expected at most the SEA's continuous "
                        "limit sea.torque_limit (%r Nm), got %r" % (sea.torque_limit,
                                                                    control.limits.torque_limit))
    recenter = dataclass_from_section(RecenterConfig, top.section("recenter", required=False))
    if control.speed.enabled and not recenter.v_max > control.speed.max_speed:
        raise top.error("recenter.v_max", "expected more than the payload's speed limit "
                        "control.speed.max_speed (%r m/s), so the bases keep up with it; got %r"
                        % (control.speed.max_speed, recenter.v_max))
    trajectory = dataclass_from_section(BaseTrajectoryConfig,
                                        top.section("base_trajectory", required=False))
    stop = dataclass_from_section(StopConfig, top.section("stop", required=False))
    for name in ("enable_timeout", "heartbeat_timeout", "hold_within"):
        if not getattr(stop, name) > 0:
            raise top.error("stop.%s" % name, "expected a positive number of seconds, got %r"
                            % (getattr(stop, name),))
    dv = top.section("devices", required=False)
    dv.unknown_keys(("delta_serial", "base_serial"))
    devices = DeviceIds(dv.integer("delta_serial", default=0, low=0, high=SERIAL_MAX),
                        dv.integer("base_serial", default=0, low=0, high=SERIAL_MAX))
    calibration = None
    if "calibration" in top.data:
        calibration = _calibration(top.section("calibration"), sea, gimbal_bits)
    return _checked_serials(RobotConfig(
        name=name, delta=delta, sea=sea, masses=masses, base=base,
        gimbal_encoder_bits=gimbal_bits, safety=safety, home_height=home_height, source=source,
        control=control, recenter=recenter, base_trajectory=trajectory, calibration=calibration,
        stop=stop, devices=devices))


SERIAL_MAX = 0xFFFFFFFF
"""The largest serial number (the handshake's 32-bit field)."""
ROBOT_FILE = "robot.yaml"
"""A robot directory's (config/robots/<robot>/) parameters over config/omnid.yaml: its devices'
serial numbers and any value of its own."""
CALIBRATION_FILE = "calibration.yaml"
"""A robot directory's calibration, the file omnid calibrate robot writes."""


def _checked_serials(cfg: RobotConfig, source: Optional[str] = None) -> RobotConfig:
    """``cfg``, or ConfigError when its calibration names another Delta than devices.delta_serial:
    the calibration of one arm must never run on another."""
    cal = cfg.calibration
    if cal is not None and cal.serial_number and cfg.devices.delta_serial \
            and cal.serial_number != cfg.devices.delta_serial:
        raise ConfigError("%s: calibration.serial: the calibration was measured on the Delta with "
                          "serial %d, but devices.delta_serial is %d (another arm's calibration?)"
                          % (source or cfg.source, cal.serial_number, cfg.devices.delta_serial))
    return cfg


def robot_config_with_calibration(cfg: RobotConfig, section: Any,
                                  source: str = "<calibration>") -> RobotConfig:
    """``cfg`` with ``section`` (a calibration file's contents, what omnid calibrate robot
    wrote) as its calibration; ConfigError naming the key when it is not one."""
    top = _Section({"calibration": section}, "", source)
    return _checked_serials(dataclasses.replace(cfg, calibration=_calibration(
        top.section("calibration"), cfg.sea, cfg.gimbal_encoder_bits)), source)


def load_calibration_file(cfg: RobotConfig, path: str) -> RobotConfig:
    """``cfg`` with the calibration file at ``path`` (read bounded, UTF-8, no aliases) as its
    calibration; ConfigError in one line naming the file and the key."""
    return robot_config_with_calibration(cfg, _read_yaml(path), source=path)


def load_robot_config(path: Optional[str] = None,
                      calibration: Optional[str] = None) -> RobotConfig:
    """Read and validate a robot file (default: config/omnid.yaml), with the calibration file
    ``calibration`` (what omnid calibrate robot wrote) as its ``calibration`` section."""
    path = path or default_robot_file()
    data = _read_yaml(path)
    source = path
    if calibration is not None:
        if not isinstance(data, Mapping):
            raise ConfigError("%s: <top>: expected a mapping" % path)
        data = dict(data)
        data["calibration"] = _read_yaml(calibration)
        source = "%s (calibration %s)" % (path, calibration)
    return robot_config_from_dict(data, source=source)


PAYLOAD_MASS = (0.01, 1000.0)
"""kg: a payload body's physical range (10 g to a tonne: beyond any Omnid team's capacity)."""
PAYLOAD_EXTENT = 20.0
"""m: a payload coordinate (COM, grasp, hinge point) within this of the payload frame."""
PAYLOAD_INERTIA = 1.0e4
"""kg m^2: an inertia entry within this."""


def payload_from_dict(data: Any, source: str = "<payload>") -> Payload:
    """Validate a payload tree: mass properties of each body, each robot's grasp, the hinges.

    A rigid payload may give ``mass``/``com``/``inertia`` at the top level instead of ``bodies``.
    """
    top = _Section(data, "", source)
    top.unknown_keys(("name", "mass", "com", "inertia", "bodies", "grasps", "hinges",
                      "calibration", "shape"))
    name = str(top.data.get("name", os.path.splitext(os.path.basename(source))[0]))
    if "calibration" in top.data:
        _payload_calibration_record(top.section("calibration"))

    def body(sec: _Section) -> Body:
        sec.unknown_keys(("mass", "com", "inertia", "name"))
        mass = sec.number("mass", low=PAYLOAD_MASS[0], high=PAYLOAD_MASS[1])
        com = sec.vec3("com", limit=PAYLOAD_EXTENT, unit="m")
        inertia = sec.vector("inertia", 9, default=(0.0,) * 9, limit=PAYLOAD_INERTIA,
                             unit="kg m^2")
        try:
            return Body(mass=mass, com=com, inertia=inertia)
        except OmnidError as e:  # (mass and com are checked above: the inertia's shape is left)
            raise sec.error("inertia", str(e).replace("Body.inertia ", ""))

    if "bodies" in top.data:
        if "mass" in top.data:
            raise top.error("mass", "give either a top-level mass or bodies, not both")
        bodies = tuple(body(sec) for sec in top.items("bodies"))
    else:
        bodies = (body(_Section({k: top.data[k] for k in ("mass", "com", "inertia")
                                 if k in top.data}, "", source)),)
    grasps = []
    for sec in top.items("grasps"):
        sec.unknown_keys(("position", "body", "rpy", "robot"))
        g_body = sec.integer("body", default=0, low=0, high=len(bodies) - 1)
        grasps.append(Grasp(position=sec.vec3("position", limit=PAYLOAD_EXTENT, unit="m"),
                            body=g_body,
                            rpy=sec.vec3("rpy", default=(0.0, 0.0, 0.0))))
    hinges = []
    if "hinges" in top.data:
        for sec in top.items("hinges"):
            sec.unknown_keys(("point", "axis", "parent", "child"))
            axis = sec.vec3("axis")
            if math.sqrt(sum(a * a for a in axis)) < 1e-9:
                raise sec.error("axis", "expected a non-zero vector, got %r" % (list(axis),))
            hinges.append(Hinge(point=sec.vec3("point", limit=PAYLOAD_EXTENT, unit="m"),
                                axis=axis,
                                parent=sec.integer("parent", default=0, low=0, high=len(bodies) - 1),
                                child=sec.integer("child", default=1, low=0, high=len(bodies) - 1)))
    if len(hinges) != len(bodies) - 1:
        raise top.error("hinges", "expected %d hinge(s) joining %d bodies, got %d"
                        % (len(bodies) - 1, len(bodies), len(hinges)))
    shape = _payload_shape(top, len(bodies)) if "shape" in top.data else ()
    try:
        return Payload(name=name, bodies=bodies, grasps=tuple(grasps), hinges=tuple(hinges),
                       shape=shape)
    except OmnidError as e:
        raise ConfigError("%s: %s" % (source, e))


PAYLOAD_SOLIDS_MAX = 100
"""A payload file's ``shape``: at most this many solids (each one rviz marker)."""


def _payload_shape(top: "_Section", n_bodies: int) -> Tuple[Solid, ...]:
    """A payload file's ``shape``: the solids rviz draws it with (omnid.model.visual), each
    ``{type: box, size: [x, y, z], position: [x, y, z], rpy: [r, p, y], body: k}``,
    ``{type: sphere, diameter: d, position: [...], body: k}``, or a cylinder (a pipe)
    ``{type: cylinder, diameter: d, from: [...], to: [...], body: k}`` (or ``length``,
    ``position`` and ``rpy``, its axis along its own z); m and rad in the payload frame."""
    items = top.items("shape")
    if len(items) > PAYLOAD_SOLIDS_MAX:
        raise top.error("shape", "expected at most %d solids, got %d"
                        % (PAYLOAD_SOLIDS_MAX, len(items)))
    solids = []
    for sec in items:
        kind = sec.data.get("type")
        if kind not in ("box", "cylinder", "sphere"):
            raise sec.error("type", "expected box, cylinder or sphere, got %r" % (_short(kind),))
        known = {"box": ("type", "size", "position", "rpy", "body"),
                 "sphere": ("type", "diameter", "position", "body"),
                 "cylinder": ("type", "diameter", "from", "to", "length", "position", "rpy",
                              "body")}[kind]
        sec.unknown_keys(known)
        body = sec.integer("body", default=0, low=0, high=n_bodies - 1)
        size_of = lambda k: sec.number(k, positive=True, high=SOLID_SIZE_MAX)  # noqa: E731
        if kind == "box":
            size = sec.vec3("size", limit=SOLID_SIZE_MAX, unit="m")
            if not all(v > 0 for v in size):
                raise sec.error("size", "expected 3 positive extents (m), got %r"
                                % (list(size),))
        elif kind == "sphere":
            size = (size_of("diameter"),) * 3
        if kind == "cylinder" and ("from" in sec.data or "to" in sec.data):
            for k in ("length", "position", "rpy"):
                if k in sec.data:
                    raise sec.error(k, "give a cylinder either from and to, or length, "
                                       "position and rpy, not both")
            ends = [sec.vector(k, limit=PAYLOAD_EXTENT, unit="m") for k in ("from", "to")]
            diameter = size_of("diameter")
            if math.sqrt(sum((a - b) ** 2 for a, b in zip(*ends))) <= 1e-6:
                raise sec.error("to", "expected the cylinder's ends apart, got both %r"
                                % (list(ends[0]),))
            solids.append(Solid.between(ends[0], ends[1], diameter, body))
            continue
        if kind == "cylinder":
            diameter = size_of("diameter")
            size = (diameter, diameter, size_of("length"))
        solids.append(Solid(kind, size, sec.vec3("position", limit=PAYLOAD_EXTENT, unit="m"),
                            sec.vec3("rpy", default=(0.0, 0.0, 0.0), limit=100.0, unit="rad")
                            if kind != "sphere" else (0.0, 0.0, 0.0), body))
    return tuple(solids)


PAYLOAD_CALIBRATION_KEYS = ("bag", "date", "source", "segments", "mass_sigma", "com_sigma",
                            "com_observed", "tilt_spread_deg")


def _payload_calibration_record(sec: "_Section") -> None:
    """A payload file's ``calibration``: the record omnid calibrate payload wrote with its
    estimate (its sigmas, which COM components the recording observed, the bag, the date);
    validated, and not used by the controllers."""
    if not isinstance(sec.data, Mapping):
        raise sec.error("", "expected a mapping (omnid calibrate payload's record), got %r"
                        % (_short(sec.data),))
    sec.unknown_keys(PAYLOAD_CALIBRATION_KEYS)
    for key in ("bag", "date", "source"):
        v = sec.data.get(key, "")
        if not isinstance(v, str) or len(v) > 300:
            raise sec.error(key, "expected a text of at most 300 characters, got %r" % (_short(v),))
    if "segments" in sec.data:
        sec.integer("segments", low=0, high=10000)
    if "mass_sigma" in sec.data:
        sec.number("mass_sigma", non_negative=True, high=PAYLOAD_MASS[1])
    if "tilt_spread_deg" in sec.data:
        sec.number("tilt_spread_deg", low=0.0, high=180.0)
    sigma = sec.data.get("com_sigma", [None] * 3)
    if not isinstance(sigma, list) or len(sigma) != 3 or not all(
            v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)
                          and math.isfinite(v) and 0 <= v <= PAYLOAD_EXTENT) for v in sigma):
        raise sec.error("com_sigma", "expected 3 sigmas (m, null where not observed), got %r"
                        % (_short(sigma),))
    observed = sec.data.get("com_observed", [False] * 3)
    if not isinstance(observed, list) or len(observed) != 3 or not all(
            isinstance(v, bool) for v in observed):
        raise sec.error("com_observed", "expected 3 booleans, got %r" % (_short(observed),))


def load_payload(path: str) -> Payload:
    """Read and validate a payload file (see config/payloads/)."""
    return payload_from_dict(_read_yaml(path), source=path)

