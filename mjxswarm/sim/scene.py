"""Scene builder: N hexapods attached into an arena with ``mujoco.MjSpec``.

``build_scene(SceneConfig(...))`` returns a :class:`Scene`: the compiled ``MjModel`` (one
model per experiment), an :class:`IndexTable` of numpy id arrays per robot (names are
resolved once here, so kernels only gather) and the facts of the arena.  Robots are
attached with the prefix ``r<i>/``; nothing is duplicated by hand.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Optional

import mujoco
import numpy as np

from mjxswarm.config import check_choice, check_instance, check_int, check_numbers, check_range
from mjxswarm.sim import arenas, robot

# Default start layouts per arena: (layout, spacing, heading spread in rad).  The thesis:
# random directions (Ch3/4 Env-1, Ch5), a smaller spread before the step (Ch3 Env-2), robots
# aligned along the x-axis (Ch7).  Spacings and spreads are ours.
_DEFAULT_PLACEMENT = {
  'flat': ('grid', 1.0, math.pi),
  'corridor': ('grid', 1.0, math.pi),
  'step': ('grid', 1.0, math.pi / 4),
  'rough': ('grid', 1.0, math.pi),
  'arena': ('grid', 1.0, math.pi),
}


@dataclasses.dataclass(frozen=True)
class Placement:
  """Where robots start and which way they face; sampled at every ``reset(key)``.

  Attributes:
    layout: ``'grid'`` (rows of ``columns`` robots, centred on ``origin``) or ``'line'``
      (robots in a row along x, Ch7 Fig 7.1).
    spacing: distance between neighbouring slots (m); must exceed the robot's 0.8 m span.
    origin: (x, y) of the layout's centre.
    columns: robots per grid row (None: as square as the arena's width allows).
    heading: mean heading of the robots' fronts (rad, 0 = +x).
    heading_spread: headings are uniform in heading ± spread (π: any direction).
    jitter: uniform position noise (m) per axis, at most (spacing - 0.8) / 2.
  """

  layout: str = 'grid'
  spacing: float = 1.0
  origin: tuple = (0.0, 0.0)
  columns: Optional[int] = None
  heading: float = 0.0
  heading_spread: float = math.pi
  jitter: float = 0.1

  def __post_init__(self):
    check_choice('Placement', 'layout', self.layout, ['grid', 'line'])
    check_range('Placement', 'spacing', self.spacing, 0.8, arenas.MAX_EXTENT, note=' (m; 0.8 m is the robot span)')
    check_numbers('Placement', 'origin', self.origin, 2, -arenas.MAX_EXTENT, arenas.MAX_EXTENT, note=' (x, y in m)')
    if self.columns is not None:
      check_int('Placement', 'columns', self.columns, note=' or None')
    check_range('Placement', 'heading', self.heading, -2 * math.pi, 2 * math.pi, note=' (rad)')
    check_range('Placement', 'heading_spread', self.heading_spread, 0.0, math.pi, note=' (rad)')
    check_range('Placement', 'jitter', self.jitter, note=' (m)')
    if not 0 <= self.jitter <= 0.5 * (self.spacing - 0.8) + 1e-9:
      raise ValueError(
        f'Placement.jitter={self.jitter}, Placement.spacing={self.spacing}: jitter allowed 0 .. '
        f'(spacing - 0.8) / 2 = {(self.spacing - 0.8) / 2:.3f} (slots must not overlap)'
      )


INT32_MAX = 2**31 - 1
MAX_ROBOTS = 1024
"""Most robots in one scene (ours; the thesis's largest swarm has 10): the camera and IR
kernels hold (robots, robots) matrices per scene and MJX's collision pairs grow as robots²."""

ROBOT_REACH = 0.4
"""How far a robot reaches from its torso centre in any heading (m): half the 0.8 m span."""


def start_area(arena: arenas.ArenaConfig) -> Optional[tuple]:
  """(x0, x1, y0, y1) that every robot must start inside, walls' inner faces; None: open.

  Corridor (Ch3/Ch4 Env-1): between the back and front walls and the side walls.  Step
  (Ch3 Env-2, Ch6): the same, but before the step's face (its foot, for an obtuse face).
  Target arena (Ch5): inside its four walls.
  """
  if isinstance(arena, arenas.Step):
    hw = 0.5 * arena.width
    return arena.x_start, arena.face_front, -hw, hw
  if isinstance(arena, arenas.Corridor):
    hw = 0.5 * arena.width
    return arena.x_start, arena.x_end, -hw, hw
  if isinstance(arena, arenas.TargetArena):
    s = 0.5 * arena.side
    return -s, s, -s, s
  return None


def default_placement(arena: arenas.ArenaConfig, robots: int) -> Placement:
  """The arena's default layout (``_DEFAULT_PLACEMENT``) for ``robots`` robots.

  In a corridor, rows are as wide as the walls allow (reach + jitter clear of both side
  walls); a grid that would reach the back wall behind the start (more than 40 robots in
  the default corridor) is moved forward along +x until its last row clears that wall.
  """
  layout, spacing, spread = _DEFAULT_PLACEMENT[arena.name]
  jitter = Placement.jitter
  columns = None
  if isinstance(arena, arenas.Corridor):
    clear = 2.0 * (ROBOT_REACH + jitter)
    columns = max(1, int((arena.width - clear + 1e-9) // spacing) + 1)
  p = Placement(layout=layout, spacing=spacing, columns=columns, heading_spread=spread)
  area = start_area(arena)
  if area is not None:
    back = _grid_slots(robots, p)[:, 0].min() - ROBOT_REACH - jitter
    if back < area[0]:
      p = dataclasses.replace(p, origin=(float(p.origin[0] + area[0] - back), p.origin[1]))
  return p


def check_placement(config: 'SceneConfig') -> None:
  """Raises ValueError unless every start slot keeps the robot (reach + jitter) inside the
  arena's walls (:func:`start_area`; open arenas accept any placement) and within
  ``arenas.MAX_EXTENT`` of the origin."""
  p = config.placement
  slots = _grid_slots(config.robots, p)
  far = float(np.abs(slots).max()) + ROBOT_REACH + p.jitter
  if far > arenas.MAX_EXTENT:
    raise ValueError(
      f'SceneConfig.placement={p}: the {config.robots} robots would start up to {far:.3g} m from the '
      f'origin; at most arenas.MAX_EXTENT = {arenas.MAX_EXTENT:g} m (float32 physics): use fewer '
      'robots, a smaller spacing or another origin'
    )
  area = start_area(config.arena)
  if area is None:
    return
  reach = ROBOT_REACH + p.jitter
  lo, hi = slots.min(0) - reach, slots.max(0) + reach
  x0, x1, y0, y1 = area
  tol = 1e-9
  if lo[0] < x0 - tol or hi[0] > x1 + tol or lo[1] < y0 - tol or hi[1] > y1 + tol:
    raise ValueError(
      f'SceneConfig.placement={p}: the {config.robots} robots (reach {ROBOT_REACH} m + jitter '
      f'{p.jitter} m) would start over x {lo[0]:.3g}..{hi[0]:.3g}, y {lo[1]:.3g}..{hi[1]:.3g} m, '
      f'outside the {config.arena.name} arena\'s start area x {x0:.3g}..{x1:.3g}, '
      f'y {y0:.3g}..{y1:.3g} m (inside its walls); use fewer robots (SceneConfig.robots), '
      'another origin, spacing or columns'
    )


@dataclasses.dataclass(frozen=True)
class ContactBudget:
  """Contact and constraint budgets per scene.

  None derives a value from the number of robots N: ``contacts = 12 N + 8`` (six feet per
  robot plus bodies touching each other and the world) and
  ``constraints = 4 contacts + 12 N`` (pyramidal cones give 4 rows per condim-3 contact,
  plus joint-limit rows).  Warp uses them as ``naconmax = contacts × scenes`` and
  ``njmax = constraints``; the JAX backend as ``max_contact_points = contacts`` (and
  ``max_geom_pairs`` if given).  Overflow is flagged per scene, never dropped silently.
  """

  contacts: Optional[int] = None
  constraints: Optional[int] = None
  max_geom_pairs: Optional[int] = None

  def __post_init__(self):
    for name in ('contacts', 'constraints', 'max_geom_pairs'):
      v = getattr(self, name)
      if v is not None:
        check_int('ContactBudget', name, v, high=INT32_MAX, note=' or None (MuJoCo and Warp count in int32)')

  def resolve(self, robots: int) -> dict:
    contacts = self.contacts if self.contacts is not None else 12 * robots + 8
    constraints = self.constraints if self.constraints is not None else 4 * contacts + 12 * robots
    return dict(contacts=contacts, constraints=constraints, max_geom_pairs=self.max_geom_pairs)

  def warp(self, robots: int, batch: int) -> dict:
    """``mjx.make_data`` arguments for Warp: the contact budget is a total over the batch."""
    b = self.resolve(robots)
    return dict(naconmax=b['contacts'] * batch, njmax=b['constraints'])


@dataclasses.dataclass(frozen=True)
class SceneConfig:
  """What to build: an arena, N robots of one variant, their start placement, budgets."""

  arena: arenas.ArenaConfig = arenas.Flat()
  robots: int = 1
  robot: robot.RobotConfig = robot.RobotConfig()
  placement: Optional[Placement] = None
  budget: ContactBudget = ContactBudget()

  def __post_init__(self):
    check_int('SceneConfig', 'robots', self.robots, high=MAX_ROBOTS)
    if not isinstance(self.arena, tuple(arenas.ARENAS.values())):
      raise ValueError(f'SceneConfig.arena={self.arena!r}; allowed: configs of {sorted(arenas.ARENAS)}')
    check_instance('SceneConfig', 'robot', self.robot, robot.RobotConfig)
    check_instance('SceneConfig', 'budget', self.budget, ContactBudget)
    if self.placement is None:
      object.__setattr__(self, 'placement', default_placement(self.arena, self.robots))
    if not isinstance(self.placement, Placement):
      raise ValueError(f'SceneConfig.placement={self.placement!r}; must be a Placement or None')
    check_placement(self)


@dataclasses.dataclass(frozen=True)
class IndexTable:
  """Ids per robot, resolved once at build time (shapes: N robots)."""

  torso_body: np.ndarray  # (N,)
  root_qpos: np.ndarray  # (N,) first qpos address of the free joint (x y z qw qx qy qz)
  root_dof: np.ndarray  # (N,) first dof address of the free joint
  joint: np.ndarray  # (N, 12) joint ids, controller order (robot.JOINTS)
  joint_qpos: np.ndarray  # (N, 12)
  joint_dof: np.ndarray  # (N, 12)
  joint_range: np.ndarray  # (N, 12, 2) float
  actuator: np.ndarray  # (N, 12)
  act: np.ndarray  # (N, 12) activation addresses (integrated targets)
  foot_geom: np.ndarray  # (N, 6)
  body_geom: np.ndarray  # (N, 3 to 5) shell_l, shell_r, tail[, carapace][, ramp]
  touch_site: np.ndarray  # (N, 6)
  touch_sensor: np.ndarray  # (N, 6) sensordata addresses of the feet's contact sensors
  led_site: np.ndarray  # (N, 2) front, rear
  camera_site: np.ndarray  # (N,)
  ir_site: np.ndarray  # (N, 5) robot.IR_SITES order
  geom_robot: np.ndarray  # (ngeom,) robot index owning each geom, -1 for the world
  landmark_site: np.ndarray  # (K,) landmark LED sites (arena), may be empty


@dataclasses.dataclass(frozen=True)
class Scene:
  config: SceneConfig
  model: mujoco.MjModel
  index: IndexTable
  info: dict

  @property
  def robots(self) -> int:
    return self.config.robots

  def facts(self) -> dict:
    """JSON-able scene facts (used by ``mjxswarm info``)."""
    m = self.model
    budget = self.config.budget.resolve(self.robots)
    return dict(
      arena=self.config.arena.name,
      robots=self.robots,
      nq=m.nq,
      nv=m.nv,
      nu=m.nu,
      na=m.na,
      nbody=m.nbody,
      ngeom=m.ngeom,
      nsite=m.nsite,
      contact_budget=budget,
      joint_range=self.config.robot.joint_range,
      shell=self.config.robot.shell,
      carapace=self.config.robot.carapace,
      ramp=self.config.robot.ramp,
      **{k: v for k, v in self.info.items() if k != 'arena'},
    )


def _grid_slots(n: int, p: Placement) -> np.ndarray:
  k = np.arange(n)
  if p.layout == 'line':
    x, y = (k - (n - 1) / 2.0) * p.spacing, np.zeros(n)
  else:
    cols = min(p.columns or int(math.ceil(math.sqrt(n))), n)
    rows = int(math.ceil(n / cols))
    row, col = k // cols, k % cols  # rows go back along -x, columns across y
    x = -(row - (rows - 1) / 2.0) * p.spacing
    y = (col - (cols - 1) / 2.0) * p.spacing
  return np.stack([x + p.origin[0], y + p.origin[1]], axis=1)


def start_slots(config: SceneConfig) -> np.ndarray:
  """(N, 2) slot centres of the start layout (``reset`` adds jitter and headings)."""
  return _grid_slots(config.robots, config.placement)


def build_scene(config: SceneConfig) -> Scene:
  """Compiles the arena with ``config.robots`` robots; returns the model and index table."""
  spec = mujoco.MjSpec()
  spec.modelname = f'mjxswarm_{config.arena.name}_{config.robots}'
  spec.compiler.degree = False
  info = arenas.add_arena(spec, config.arena)
  budget = config.budget.resolve(config.robots)
  spec.add_numeric(name='max_contact_points', data=[budget['contacts']])
  if budget['max_geom_pairs'] is not None:
    spec.add_numeric(name='max_geom_pairs', data=[budget['max_geom_pairs']])
  rspec = robot.robot_spec(config.robot)
  slots = start_slots(config)
  quat0 = [math.cos(-math.pi / 4), 0.0, 0.0, math.sin(-math.pi / 4)]  # front (+y) -> +x
  for i in range(config.robots):
    frame = spec.worldbody.add_frame(pos=[slots[i, 0], slots[i, 1], robot.STAND_HEIGHT + 0.005], quat=quat0)
    spec.attach(rspec.copy(), prefix=f'r{i}/', frame=frame)
  model = spec.compile()
  return Scene(config=config, model=model, index=index_table(model, config), info=info)


def _ids(model, kind, names):
  out = []
  for name in names:
    obj = getattr(model, kind)(name)
    out.append(obj.id)
  return np.asarray(out, dtype=np.int32)


def index_table(m: mujoco.MjModel, config: SceneConfig) -> IndexTable:
  n = config.robots
  p = [f'r{i}/' for i in range(n)]
  per = lambda kind, names: np.stack([_ids(m, kind, [q + s for s in names]) for q in p])
  joint = per('joint', robot.JOINTS)
  actuator = per('actuator', robot.JOINTS)
  torso = _ids(m, 'body', [q + 'torso' for q in p])
  root = _ids(m, 'joint', [q + 'root' for q in p])
  geom_robot = np.full(m.ngeom, -1, dtype=np.int32)
  body_robot = np.full(m.nbody, -1, dtype=np.int32)
  for i, b in enumerate(torso):
    # the robot's bodies are the subtree of its torso
    for k in range(m.nbody):
      r = k
      while r > 0 and r != b:
        r = m.body_parentid[r]
      if r == b:
        body_robot[k] = i
  geom_robot[:] = body_robot[m.geom_bodyid]
  landmarks = [k for k in range(m.nsite) if m.site(k).name.startswith('landmark_')]
  return IndexTable(
    torso_body=torso,
    root_qpos=m.jnt_qposadr[root].astype(np.int32),
    root_dof=m.jnt_dofadr[root].astype(np.int32),
    joint=joint,
    joint_qpos=m.jnt_qposadr[joint].astype(np.int32),
    joint_dof=m.jnt_dofadr[joint].astype(np.int32),
    joint_range=m.jnt_range[joint].astype(np.float32),
    actuator=actuator,
    act=m.actuator_actadr[actuator].astype(np.int32),
    foot_geom=per('geom', robot.FEET),
    body_geom=per('geom', config.robot.body_geoms),
    touch_site=per('site', robot.TOUCH_SITES),
    touch_sensor=m.sensor_adr[per('sensor', robot.CONTACT_SENSORS)].astype(np.int32),
    led_site=per('site', robot.LED_SITES),
    camera_site=_ids(m, 'site', [q + 'camera' for q in p]),
    ir_site=per('site', robot.IR_SITES),
    geom_robot=geom_robot,
    landmark_site=np.asarray(landmarks, dtype=np.int32),
  )
