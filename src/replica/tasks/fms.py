"""Tool insertion in a flexible manufacturing cell (thesis Sect. 4.4), as a MuJoCo stand-in.

The thesis monitored real insertions of tools by an ABB IRB 2000 arm into the tool exchanger of a
machining centre and into the clamps of a tool pallet, recording the six signals of a wrist
force/torque sensor. Those recordings are lost, so this module regenerates the experiment in
simulation. What stands in for what:

* **The arm** is a carrier body on three slide joints, each driven by a stiff position servo
  (``Clamp.servo_kp`` N/m, weight fed forward). The IRB 2000's dynamics, its own compliance and
  its controller are not modelled; the carrier does not rotate.
* **The wrist sensor** is MuJoCo's force and torque sensors at the flange, read through the
  cell's sensor chain (:class:`replica.tasks.zebra.sensor.ForceSensor`: white noise, a 10-bit
  converter here with a 0.25 N / 0.025 N m resolution, since the IRB sensor's range is not given,
  and the cell's 4 Hz second-order Butterworth filter at 140 Hz). The signals keep the weight of the
  gripper and the tool (no compensation), so the samples before contact and after the release point
  in two fixed directions: the start region B and the end region E of the thesis.
* **The tool** is a round flange (radius 20 mm, 16 mm thick, 2 kg with its holder) with a notch
  on its +y side: between 38 and 72 degrees from the +y axis towards the clamp the flange is cut
  2 mm deep, with radial walls. The -y side is round. It hangs from the gripper by a weld
  constraint that the release (the ungrasp) switches off.
* **The clamp** has two claws hinged behind the seat, each held against a stop by a preloaded
  torsion spring (``Clamp.claw_stiffness``) and limited in how far it can open. Each claw ends in
  a rounded tooth that stands ``Clamp.mouth`` in from the flange's rim: the flange spreads the
  claws as it goes in and they snap back behind its widest point. Behind the seat is a flat stop
  (pallet) or a 90-degree V (machining-centre tool exchanger); a support plate with a rounded
  front edge runs 1 mm under the flange.

Axes follow the thesis: z (OZ) is the approach direction, y (OY) left-right along the tool centres
and x (OX) up-down, so gravity points along -x. The world frame is the clamp frame, the seated
tool's centre at its origin. Forces and torques are those the environment applies to the tool
(pushing into the clamp gives ``Fz < 0``), torques about the sensor.

What the tooth meets decides the outcome. Tool offset +y makes the +y tooth meet the flange
further forward: from +2 mm on (pallet) it lands on or inside the notch, whose wall pushes the
claw shut, and the tool gets stuck; on the round -y side the tooth slides and the claw yields
until the claw's stop (5.2 mm of opening) blocks it at -4 mm (at -3 mm the carrier's sideways
yield lets it pass or not, run by run). This is the asymmetry the thesis
describes; the numbers are this model's.

:class:`ToolInsertionCell` runs one insertion: settle, a guarded approach along z that stops on a
normal-force threshold, the push into the clamp (stopped by a force limit), a hold, the release
and a retreat, all sampled at the 140 Hz control rate; the six signals are then taken at
``n_samples`` evenly spaced instants of the fixed window (100 for the machining centre, 55 for the
pallet). :func:`unit_length` normalises them as the thesis does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from replica._validation import check_random_state, check_seed
from replica.tasks.zebra.cell import SimulationUnstable
from replica.tasks.zebra.sensor import ForceSensor, SignalProcessor

__all__ = ["Clamp", "CLAMPS", "VARIANTS", "Tool", "TOOL", "Motion", "Insertion",
           "ToolInsertionCell", "build_spec", "build_model", "unit_length", "offset_limits",
           "flange_outline", "SimulationUnstable", "TORQUE_LENGTH", "PHASES"]


@dataclass(frozen=True)
class Tool:
    """The tool's flange (m, kg): radius, thickness, the notch on the +y side (angles from the +y
    axis towards +z, degrees) and its depth, the mass with its holder, and how far in front of
    the sensor its centre lies."""

    radius: float = 0.020
    thickness: float = 0.016
    notch_from_deg: float = 38.0
    notch_to_deg: float = 72.0
    notch_depth: float = 0.002
    mass: float = 2.0
    reach: float = 0.10
    gripper_mass: float = 0.6

    @property
    def notch_corner_y(self) -> float:
        """y of the notch wall's outer corner (m): a tooth whose centre passes inside it is
        caught by the wall."""
        return self.radius * math.cos(math.radians(self.notch_from_deg))


TOOL = Tool()


@dataclass(frozen=True)
class Clamp:
    """One clamping device.

    Parameters
    ----------
    name : str
    seat : {"flat", "vee"}
        A flat stop (the pallet's clamp) or a 90-degree V (the machining centre's exchanger).
    mouth : float
        How far in from the flange's rim the claws' teeth stand at rest (m): how far each claw
        must open for a centred tool.
    tooth_radius : float
        Radius of the rounded tooth (m).
    claw_length : float
        Hinge-to-tooth distance (m).
    claw_stiffness : float
        Torsion spring of each claw (N m/rad).
    claw_preload_deg : float
        The spring's deflection when the claw rests on its stop (degrees).
    claw_max_opening : float
        How far the tooth can move out before the claw hits its outer stop (m).
    n_samples : int
        Samples per insertion (Sect. 4.4.2: 100 at the machining centre, 55 on the pallet).
    window_s : float
        The monitored window (s), from the start of the approach to after the retreat.
    offsets_mm : tuple
        The thesis's training offsets along OY (mm).
    friction : float
        Steel on steel, lubricated (an estimate).
    servo_kp : float
        Stiffness of the carrier's position servo (N/m).
    """

    name: str
    seat: str
    mouth: float
    tooth_radius: float
    claw_length: float
    claw_stiffness: float
    claw_preload_deg: float
    claw_max_opening: float
    n_samples: int
    window_s: float
    offsets_mm: tuple
    friction: float = 0.15
    servo_kp: float = 1.0e5

    def __post_init__(self):
        if self.seat not in ("flat", "vee"):
            raise ValueError(f"seat must be 'flat' or 'vee', got {self.seat!r}")
        for name in ("mouth", "tooth_radius", "claw_length", "claw_stiffness",
                     "claw_max_opening", "servo_kp"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if self.claw_max_opening <= self.mouth:
            raise ValueError("claw_max_opening must exceed mouth, or no tool could ever seat")
        if self.n_samples < 2:
            raise ValueError(f"n_samples must be at least 2, got {self.n_samples}")

    @property
    def tooth_y(self) -> float:
        """y of a resting tooth's centre (m)."""
        return TOOL.radius - self.mouth + self.tooth_radius

    @property
    def tooth_z(self) -> float:
        """z of the teeth (m): just touching the seated tool behind its widest point."""
        r = TOOL.radius + self.tooth_radius
        return -math.sqrt(max(r * r - self.tooth_y ** 2, 0.0)) + 0.0002

    @property
    def max_angle(self) -> float:
        return self.claw_max_opening / self.claw_length


CLAMPS = {
    "pallet": Clamp("pallet", seat="flat", mouth=0.0030, tooth_radius=0.0005,
                    claw_length=0.040, claw_stiffness=8.0, claw_preload_deg=1.5,
                    claw_max_opening=0.0052, n_samples=55, window_s=3.1,
                    offsets_mm=(-4.0, -3.0, -2.0, -1.0, 0.0, 1.0, 3.0, 4.0)),
    "machining_centre": Clamp("machining_centre", seat="vee", mouth=0.0012,
                              tooth_radius=0.0005, claw_length=0.050, claw_stiffness=14.0,
                              claw_preload_deg=1.0, claw_max_opening=0.0075, n_samples=100,
                              window_s=2.6,
                              offsets_mm=(0.0, 1.0, 2.0, 3.0)),
}
VARIANTS = tuple(CLAMPS)

#: torques enter the feature vector divided by this length (m), so that N and N m compare
TORQUE_LENGTH = 0.1

#: the phases of an insertion, in order; ``Insertion.phase`` holds their indices
PHASES = ("approach", "insert", "hold", "release")


@dataclass(frozen=True)
class Motion:
    """Speeds, thresholds and durations of one insertion (this model's choices)."""

    control_hz: float = 140.0
    substeps: int = 4
    gap: float = 0.004               # the start lies this far before any first touch (m)
    approach_speed: float = 0.02     # m/s, guarded move along +z
    insert_speed: float = 0.012      # m/s
    overtravel: float = 0.0025       # the push aims this far beyond the seat (m)
    contact_threshold: float = 1.5   # N: contact when the compensated Fz falls below -this
    force_limit: float = 50.0        # N: the push stops advancing above this force
    hold_s: float = 0.15
    release_dwell_s: float = 0.10
    retreat: float = 0.008           # m
    retreat_speed: float = 0.04      # m/s
    settle_cycles: int = 20
    repeatability: float = 2.5e-4    # sd of the position error per axis, run to run (m)
    friction_spread: float = 0.3     # friction varies by up to this fraction, run to run

    def __post_init__(self):
        for name in ("control_hz", "gap", "approach_speed", "insert_speed", "contact_threshold",
                     "force_limit", "retreat_speed"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if self.substeps < 1 or self.settle_cycles < 1:
            raise ValueError("substeps and settle_cycles must be at least 1")
        if self.repeatability < 0:
            raise ValueError("repeatability must be non-negative")
        if not 0 <= self.friction_spread < 1:
            raise ValueError("friction_spread must lie in [0, 1)")

    @property
    def timestep(self) -> float:
        return 1.0 / (self.control_hz * self.substeps)



def offset_limits(variant: str) -> dict:
    """The offsets (mm) an insertion accepts, per axis: beyond them the flange would miss the
    claws, start inside the clamp or hit the claws' arms rather than their teeth."""
    _clamp(variant)
    return {"x": (-3.0, 3.0), "y": (-5.0, 5.0), "z": (-3.0, 3.0)}


def _clamp(variant: str) -> Clamp:
    if variant not in CLAMPS:
        raise ValueError(f"unknown variant {variant!r}; expected one of {sorted(CLAMPS)}")
    return CLAMPS[variant]


# ------------------------------------------------------------------------------ the scene
_TOWARD_X = [math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0]   # geom z -> world x
_TOWARD_Y = [math.cos(math.pi / 4), -math.sin(math.pi / 4), 0.0, 0.0]  # geom z -> world y


def _quat_x(angle: float) -> list[float]:
    return [math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0]


def flange_outline(tool: Tool = TOOL, samples: int = 180) -> np.ndarray:
    """The flange's outline in the y-z plane (m, columns y and z), notch included."""
    a = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)
    deg = np.degrees(a)
    r = np.where((deg > tool.notch_from_deg) & (deg < tool.notch_to_deg),
                 tool.radius - tool.notch_depth, tool.radius)
    return np.column_stack([r * np.cos(a), r * np.sin(a)])


def _add_flange(spec, body, tool: Tool, style: dict) -> None:
    """The flange as convex pieces: a core cylinder at the notch's depth and three pie slices
    of the full radius that leave the notch open (MuJoCo collides with convex hulls)."""
    h = tool.thickness / 2
    body.add_geom(name="flange_core", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=[tool.radius - tool.notch_depth, h, 0], quat=_TOWARD_X, mass=0.01,
                  **style)
    start = math.radians(tool.notch_to_deg)
    span = 2 * math.pi - math.radians(tool.notch_to_deg - tool.notch_from_deg)
    for k in range(3):
        a = start + span * np.linspace(k / 3, (k + 1) / 3, 25)
        ring = [(0.0, 0.0)] + [(tool.radius * math.cos(t), tool.radius * math.sin(t)) for t in a]
        verts = [[x, y, z] for x in (-h, h) for y, z in ring]
        spec.add_mesh(name=f"flange_slice_{k}", uservert=np.ravel(verts).tolist())
        body.add_geom(name=f"flange_{k}", type=mujoco.mjtGeom.mjGEOM_MESH,
                      meshname=f"flange_slice_{k}", mass=0.01, **style)


def build_spec(variant: str = "pallet") -> mujoco.MjSpec:
    """The uncompiled ``MjSpec`` of one clamp (``"pallet"`` or ``"machining_centre"``)."""
    cl = _clamp(variant)
    tool = TOOL
    mo = Motion()
    spec = mujoco.MjSpec()
    spec.modelname = f"fms_{variant}"
    spec.compiler.degree = False   # angles (springref, range) in radians
    opt = spec.option
    opt.timestep = mo.timestep
    opt.gravity = [-9.81, 0.0, 0.0]
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    world = spec.worldbody
    world.add_light(name="key", pos=[0.4, -0.3, -0.3], dir=[-0.6, 0.4, 0.6])
    contact = dict(friction=[cl.friction, 0.005, 0.0001], solref=[0.005, 1.0], condim=3)
    fixed = dict(contype=0, conaffinity=1, rgba=[0.45, 0.47, 0.50, 1], **contact)
    look = dict(contype=0, conaffinity=0, group=2)
    # the carrier (the arm), the sensor flange, the gripper and the tool
    z0 = _start_z(cl, tool, mo) - tool.reach
    carrier = world.add_body(name="carrier", pos=[0, 0, z0], gravcomp=1)
    for axis, name in (([1, 0, 0], "arm_x"), ([0, 1, 0], "arm_y"), ([0, 0, 1], "arm_z")):
        carrier.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis,
                          damping=1000.0)
    carrier.add_geom(name="arm_link", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                     size=[0.03, 0.03, 0], pos=[0, 0, -0.045], mass=1.0,
                     rgba=[0.85, 0.55, 0.15, 1], **look)
    wrist = carrier.add_body(name="wrist", pos=[0, 0, 0])
    wrist.add_site(name="ft_site", pos=[0, 0, 0], size=[0.004, 0, 0])
    wrist.add_geom(name="ft_body", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                   size=[0.03, 0.0075, 0], pos=[0, 0, 0.0075], mass=0.1,
                   rgba=[0.55, 0.6, 0.65, 1], **look)
    wrist.add_geom(name="gripper", type=mujoco.mjtGeom.mjGEOM_BOX,
                   size=[0.02, 0.015, 0.03], pos=[0, 0, 0.05], mass=tool.gripper_mass - 0.1,
                   rgba=[0.2, 0.2, 0.22, 1], **look)
    tbody = world.add_body(name="tool", pos=[0, 0, z0 + tool.reach])
    tbody.add_freejoint(name="tool_free")
    tbody.add_geom(name="holder", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                   size=[0.012, 0.03, 0], pos=[0.03, 0, 0], quat=_TOWARD_X,
                   mass=tool.mass / 2, rgba=[0.7, 0.7, 0.72, 1], **look)
    tbody.add_geom(name="cutter", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                   size=[0.008, 0.03, 0], pos=[-0.03, 0, 0], quat=_TOWARD_X,
                   mass=tool.mass / 2 - 0.04, rgba=[0.5, 0.5, 0.55, 1], **look)
    _add_flange(spec, tbody, tool, dict(contype=1, conaffinity=0,
                                        rgba=[0.75, 0.75, 0.78, 1], **contact))
    tbody.add_site(name="tool_centre", pos=[0, 0, 0], size=[0.002, 0, 0])
    grasp = spec.add_equality(name="grasp", type=mujoco.mjtEq.mjEQ_WELD, name1="wrist",
                              name2="tool", objtype=mujoco.mjtObj.mjOBJ_BODY)
    grasp.solref = [0.004, 1.0]
    # anchor at the tool's centre; the tool sits ``reach`` in front of the wrist, unrotated
    data = np.zeros(len(grasp.data))
    data[:11] = [0, 0, 0, 0, 0, tool.reach, 1, 0, 0, 0, 1]
    grasp.data = data
    # the clamp
    clamp = world.add_body(name="clamp", pos=[0, 0, 0])
    clamp.add_site(name="seat", pos=[0, 0, 0], size=[0.002, 0, 0])
    hx = 0.014
    if cl.seat == "flat":
        clamp.add_geom(name="stop", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, 0.016, 0.006],
                       pos=[0, 0, tool.radius + 0.006], **fixed)
    else:
        for side in (1, -1):
            ang = side * math.pi / 4
            n = np.array([math.sin(ang), math.cos(ang)])      # (y, z) direction to the face
            c = n * (tool.radius + 0.005)
            clamp.add_geom(name=f"vee_{'a' if side > 0 else 'b'}",
                           type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, 0.012, 0.005],
                           pos=[0, c[0], c[1]], quat=_quat_x(-ang), **fixed)
    top = -tool.thickness / 2 - 0.001
    z_front = -0.003
    clamp.add_geom(name="plate", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.005, 0.03, 0.02],
                   pos=[top - 0.005, 0, z_front + 0.02], **fixed)
    clamp.add_geom(name="plate_nose", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                   size=[0.005, 0.03, 0], pos=[top - 0.005, 0, z_front], quat=_TOWARD_Y,
                   **fixed)
    pre = math.radians(cl.claw_preload_deg)
    for side, tag in ((1, "a"), (-1, "b")):
        hinge_y = side * (cl.tooth_y + 0.004)
        hinge_z = cl.tooth_z + cl.claw_length
        claw = clamp.add_body(name=f"claw_{tag}", pos=[0, hinge_y, hinge_z])
        claw.add_joint(name=f"claw_{tag}", type=mujoco.mjtJoint.mjJNT_HINGE,
                       axis=[side, 0, 0], stiffness=cl.claw_stiffness, springref=-pre,
                       range=[0.0, cl.max_angle], damping=0.02, armature=1e-4,
                       solref_limit=[0.004, 1.0])
        rel = np.array([side * cl.tooth_y - hinge_y, cl.tooth_z - hinge_z])
        claw.add_geom(name=f"tooth_{tag}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[cl.tooth_radius, 0.0115, 0], pos=[0, rel[0], rel[1]],
                      quat=_TOWARD_X, mass=0.005, **fixed)
        claw.add_geom(name=f"claw_arm_{tag}", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[0.0115, 0.002, cl.claw_length / 2],
                      pos=[0, rel[0] / 2 + side * 0.0025, rel[1] / 2], mass=0.05,
                      rgba=[0.3, 0.35, 0.6, 1], **look)
    for name in ("arm_x", "arm_y", "arm_z"):
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=cl.servo_kp)
    spec.add_sensor(name="ft_force", type=mujoco.mjtSensor.mjSENS_FORCE, objname="ft_site",
                    objtype=mujoco.mjtObj.mjOBJ_SITE)
    spec.add_sensor(name="ft_torque", type=mujoco.mjtSensor.mjSENS_TORQUE, objname="ft_site",
                    objtype=mujoco.mjtObj.mjOBJ_SITE)
    return spec


def build_model(variant: str = "pallet") -> mujoco.MjModel:
    """The compiled MuJoCo model of one clamp."""
    return build_spec(variant).compile()


def _first_touch_z(cl: Clamp, tool: Tool) -> float:
    """Where the centred tool's centre is when its flange first touches the teeth (m)."""
    r = tool.radius + cl.tooth_radius
    return cl.tooth_z - math.sqrt(r * r - cl.tooth_y ** 2)


def _start_z(cl: Clamp, tool: Tool, mo: Motion) -> float:
    """The nominal start: ``gap`` before the first touch of a tool off by the largest OY
    offset, so that no run starts in contact."""
    r = tool.radius + cl.tooth_radius
    dy = max(abs(v) for v in offset_limits(cl.name)["y"]) * 1e-3
    return cl.tooth_z - math.sqrt(r * r - (cl.tooth_y - dy) ** 2) - mo.gap


# ------------------------------------------------------------------------------ running
def unit_length(wrench, torque_length: float = TORQUE_LENGTH) -> np.ndarray:
    """Force and torque samples normalised to unit length (Sect. 4.4.2): each row
    ``(Fx, Fy, Fz, Mx/l, My/l, Mz/l)`` divided by its norm, torques first divided by ``l``."""
    w = np.array(wrench, dtype=float, ndmin=2)
    if w.shape[-1] != 6:
        raise ValueError(f"wrench must have 6 columns (Fx, Fy, Fz, Mx, My, Mz), got {w.shape}")
    w[:, 3:] /= torque_length
    n = np.linalg.norm(w, axis=1, keepdims=True)
    if np.any(n == 0):
        raise ValueError("a zero wrench has no direction")
    return w / n


@dataclass
class Insertion:
    """One monitored insertion, sampled at ``n_samples`` instants of the window.

    ``wrench`` is the filtered sensor signal (N, N m; weight included), ``features`` its unit
    length version (the SOM's input), ``phase`` the index in :data:`PHASES` of each sample,
    ``contact_index`` the first sample after the contact was detected (None: no contact),
    ``release_index`` the first sample after the gripper opened, ``seated`` whether the tool
    ended in the seat, ``claw_angles`` the claws' openings (rad) per sample.
    """

    variant: str
    offset_mm: tuple
    seed: int | None
    time: np.ndarray
    wrench: np.ndarray
    features: np.ndarray
    phase: np.ndarray
    contact_index: int | None
    release_index: int
    seated: bool
    claw_angles: np.ndarray
    tool_position: np.ndarray
    trace: dict = field(default_factory=dict, repr=False)

    @property
    def n_samples(self) -> int:
        return len(self.wrench)

    def region_labels(self, label: str) -> np.ndarray:
        """Per-sample labels for the map: ``"B"`` before the contact, ``"E"`` after the release,
        ``label`` in between (Sect. 4.4.2)."""
        out = np.full(self.n_samples, label, dtype=object)
        c = self.contact_index if self.contact_index is not None else self.release_index
        out[:c] = "B"
        out[self.release_index:] = "E"
        return out


class ToolInsertionCell:
    """One simulated clamp with the carrier, the sensor chain and the insertion routine.

    Parameters
    ----------
    variant : {"pallet", "machining_centre"}
    motion : Motion, optional
    seed : int
        Seeds the sensor noise and the arm's repeatability error of every run (each run may
        pass its own ``seed``).
    """

    def __init__(self, variant: str = "pallet", motion: Motion | None = None, seed: int = 0):
        self.clamp = _clamp(variant)
        self.variant = variant
        self.motion = motion if motion is not None else Motion()
        if not isinstance(self.motion, Motion):
            raise TypeError(f"motion must be a Motion, got {type(self.motion).__name__}")
        spec = build_spec(variant)
        spec.option.timestep = self.motion.timestep
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.seed = check_seed(seed)
        self.sensor = ForceSensor(force_lsb=0.25, torque_lsb=0.025, random_state=seed)
        self.processor = SignalProcessor()
        m = self.model
        self._f = m.sensor("ft_force").adr[0]
        self._t = m.sensor("ft_torque").adr[0]
        self._eq = m.equality("grasp").id
        self._tool_q = m.jnt_qposadr[m.joint("tool_free").id]
        self._arm_q = [m.jnt_qposadr[m.joint(n).id] for n in ("arm_x", "arm_y", "arm_z")]
        self._claw_q = [m.jnt_qposadr[m.joint(n).id] for n in ("claw_a", "claw_b")]
        self._tool_body = m.body("tool").id
        self._grasped_weight = 9.81 * (TOOL.mass + TOOL.gripper_mass)
        self._empty_weight = 9.81 * TOOL.gripper_mass
        self._friction = m.geom_friction[:, 0].copy()

    # -------------------------------------------------------------- helpers
    def _load(self) -> np.ndarray:
        sd = self.data.sensordata
        return -np.concatenate([sd[self._f:self._f + 3], sd[self._t:self._t + 3]])

    def claw_spring_torque(self, angles) -> np.ndarray:
        """The springs' torques on the two claws (N m, positive opening) at ``angles`` (rad),
        computed by MuJoCo from the model; the data are left as they were."""
        d = mujoco.MjData(self.model)
        for q, a in zip(self._claw_q, np.broadcast_to(np.asarray(angles, float), (2,))):
            d.qpos[q] = a
        mujoco.mj_forward(self.model, d)
        dof = [self.model.jnt_dofadr[self.model.joint(n).id] for n in ("claw_a", "claw_b")]
        return np.array([d.qfrc_spring[i] for i in dof])

    def _check(self, grasped: bool, cmd: np.ndarray) -> None:
        d = self.data
        if not math.isfinite(float(d.qvel.sum())):
            raise SimulationUnstable(f"the simulation diverged at t = {d.time:.4f} s")
        if grasped:
            err = float(np.linalg.norm(d.qpos[self._arm_q] - cmd))
            if err > 0.01:
                raise SimulationUnstable(
                    f"the carrier is {err * 1e3:.1f} mm from its command at t = {d.time:.3f} s")

    def _validate_offset(self, dx, dy, dz):
        lim = offset_limits(self.variant)
        for axis, v in (("x", dx), ("y", dy), ("z", dz)):
            if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
                raise ValueError(f"d{axis}_mm must be a finite number (mm), got {v!r}")
            lo, hi = lim[axis]
            if not lo <= v <= hi:
                raise ValueError(
                    f"d{axis}_mm = {v} is impossible for the {self.variant} clamp: offsets "
                    f"along O{axis.upper()} must lie in [{lo}, {hi}] mm")

    # -------------------------------------------------------------- one insertion
    def run(self, dy_mm: float = 0.0, dx_mm: float = 0.0, dz_mm: float = 0.0,
            seed: int | None = None, keep_trace: bool = False) -> Insertion:
        """One insertion with the wrist off its goal by ``(dx_mm, dy_mm, dz_mm)`` (mm; +z: the
        wrist is ahead of where it should be, so the contact comes earlier)."""
        self._validate_offset(dx_mm, dy_mm, dz_mm)
        m, d, mo, cl = self.model, self.data, self.motion, self.clamp
        rng = check_random_state(self.seed if seed is None else seed)
        self.sensor.reseed(rng.integers(2**32))
        err = np.array([dx_mm, dy_mm, dz_mm]) * 1e-3 + mo.repeatability * rng.standard_normal(3)
        m.geom_friction[:, 0] = self._friction * (1 + mo.friction_spread * rng.uniform(-1, 1))
        mujoco.mj_resetData(m, d)
        d.eq_active[self._eq] = 1
        start = err.copy()
        d.qpos[self._arm_q] = start
        d.qpos[self._tool_q:self._tool_q + 3] = m.body("tool").pos + start
        d.qpos[self._tool_q + 3:self._tool_q + 7] = [1, 0, 0, 0]
        kp = cl.servo_kp
        cmd = start.copy()

        def set_ctrl(weight):
            d.ctrl[0] = cmd[0] + weight / kp
            d.ctrl[1] = cmd[1]
            d.ctrl[2] = cmd[2]

        set_ctrl(self._grasped_weight)
        prev = cmd.copy()
        mujoco.mj_forward(m, d)
        self.processor.reset(self._load())
        for _ in range(mo.settle_cycles):
            mujoco.mj_step(m, d, nstep=mo.substeps)
            self.processor.update(self.sensor.read(self._load()))
        weight = self.processor.filtered.copy()
        n = int(round(cl.window_s * mo.control_hz))
        dt = 1.0 / mo.control_hz
        sig = np.empty((n, 6))
        claws = np.empty((n, 2))
        tool = np.empty((n, 3))
        phase = np.empty(n, dtype=np.int8)
        push_travel = (0.0 - _first_touch_z(cl, TOOL)) + mo.overtravel
        contact_cycle = None
        release_cycle = n
        hold_end = None
        pushed = 0.0
        advancing = True
        retreated = 0.0
        grasped = True
        released_at = None
        for k in range(n):
            if contact_cycle is None:
                ph = 0
                cmd[2] += mo.approach_speed * dt
            elif hold_end is None or k < hold_end:
                ph = 1 if advancing else 2
                if advancing:
                    step = mo.insert_speed * dt
                    cmd[2] += step
                    pushed += step
                    if pushed >= push_travel:
                        advancing = False
                if hold_end is None and not advancing:
                    elapsed = (k - contact_cycle) * dt
                    nominal = push_travel / mo.insert_speed
                    hold_end = contact_cycle + int(round((max(elapsed, nominal) + mo.hold_s)
                                                         / dt))
            else:
                ph = 3
                if grasped:
                    grasped = False
                    released_at = k
                    release_cycle = k
                    d.eq_active[self._eq] = 0
                    set_ctrl(self._empty_weight)
                if (k - released_at) * dt >= mo.release_dwell_s and retreated < mo.retreat:
                    step = mo.retreat_speed * dt
                    cmd[2] -= step
                    retreated += step
            # the servo interpolates the set point over the cycle (a staircase would shake the
            # tool at the control rate and bias every sample taken at the same phase)
            target = cmd.copy()
            w = self._grasped_weight if grasped else self._empty_weight
            for i in range(1, mo.substeps + 1):
                cmd[:] = prev + (target - prev) * (i / mo.substeps)
                set_ctrl(w)
                mujoco.mj_step(m, d)
            prev = target
            self._check(grasped, cmd)
            raw = self.sensor.read(self._load())
            s = self.processor.update(raw)
            if contact_cycle is None and s[2] - weight[2] < -mo.contact_threshold:
                contact_cycle = k   # the guarded move watches the filtered signal
            elif contact_cycle is not None and advancing and ph == 1 and \
                    float(np.linalg.norm(raw[:3] - weight[:3])) > mo.force_limit:
                advancing = False   # the protective stop watches every raw sample
            sig[k] = s
            claws[k] = d.qpos[self._claw_q]
            tool[k] = d.xpos[self._tool_body]
            phase[k] = ph
        idx = np.round(np.linspace(0, n - 1, cl.n_samples)).astype(int)
        pos = tool[-1]
        seated = bool(abs(pos[1]) < 1e-3 and abs(pos[2]) < 1e-3)
        ci = None if contact_cycle is None else int(np.searchsorted(idx, contact_cycle + 1))
        ri = int(np.searchsorted(idx, release_cycle))
        wrench = sig[idx]
        trace = {}
        if keep_trace:
            trace = {"time": np.arange(n) * dt, "wrench": sig, "claws": claws, "tool": tool,
                     "phase": phase, "contact_cycle": contact_cycle,
                     "release_cycle": release_cycle}
        return Insertion(self.variant, (float(dx_mm), float(dy_mm), float(dz_mm)), seed,
                         idx * dt, wrench, unit_length(wrench), phase[idx], ci, ri, seated,
                         claws[idx], tool[idx], trace)

    def runs(self, offsets, repeats: int = 1, seed: int = 0) -> list[Insertion]:
        """``repeats`` insertions at every offset; ``offsets`` are OY offsets (mm) or
        ``(dx, dy, dz)`` triples. Run ``r`` of offset ``i`` gets the seed ``[seed, i, r]``."""
        if repeats < 1:
            raise ValueError(f"repeats must be at least 1, got {repeats}")
        out = []
        for i, off in enumerate(offsets):
            dx, dy, dz = (0.0, float(off), 0.0) if np.ndim(off) == 0 else map(float, off)
            for r in range(repeats):
                s = int(np.random.default_rng([seed, i, r]).integers(2**31))
                out.append(self.run(dy_mm=dy, dx_mm=dx, dz_mm=dz, seed=s))
        return out


def with_motion(cell: ToolInsertionCell, **changes) -> ToolInsertionCell:
    """A new cell of the same variant with some :class:`Motion` fields changed."""
    return ToolInsertionCell(cell.variant, replace(cell.motion, **changes), cell.seed)
