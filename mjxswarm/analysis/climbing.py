"""Scripted climbing probes: what the robot's body allows, before any controller is evolved.

A controller can only evolve a climb that the robot's geometry and servos permit.  These
probes bound it on the CPU with C MuJoCo (the scene model with the options a
:class:`mjxswarm.sim.physics.Env` puts on it): a scripted gait with torso-pitch feedback drives
one climber; other robots stand as stepping stones (their servos hold joints at 0).  Each
scenario is run over randomised placements and reports the fraction that reach the goal
(``docs/climbing.md`` records the measured fractions; ``scripts/climb_feasibility.py``
sweeps them).

Scenarios (the step's face at ``x_face``, thesis Ch3 §3.1.1, Ch6 §6.1):

| name       | robots | goal |
|------------|--------|------|
| `onto`     | climber behind one standing robot on flat ground | torso over the stone's and above 0.30 m, upright |
| `alone`    | climber 1 m before the 0.36 m face | torso on the step top, upright |
| `platform` | climber on a 0.21 m box (a stone's shell-top height) at the face | torso on the step top |
| `up-platform` | as `platform`, the climber on the floor 0.6 m behind the box | torso on the step top |
| `stones-2` | two stones side by side at the face, climber 1.6 m behind | torso on the step top |
| `stones-4` | 2 × 2 stones at the face, climber 2.2 m behind | torso on the step top |
| `on-stones-2` | as `stones-2`, the climber standing on the two stones | torso on the step top |
| `on-stones-4` | as `stones-4`, the climber standing on the rear row | torso on the step top |
| `stones-6`, `on-stones-6` | as `stones-4` and `on-stones-4` with 3 × 2 stones | torso on the step top |
| `walking-2`, `walking-4`, `walking-6`, `walking-10` | as `stones-K` (K/2 rows of two at the face, one robot behind), every robot walking the gait, each from its own random phase | any robot's torso on the step top, upright |
| `bridge-4`, `bridge-6`, `bridge-10` | as `walking-K`, each robot frozen while another is on its back (the bridge state) | as `walking-K` |

In the `walking-K` scenarios the stones are what the thesis describes (Ch3 §3.3, after
Fig 3.8): robots that keep walking toward the step and so press their shells against its face,
rather than robots that stand still.  The `bridge-K` scenarios add the Ch3 controller's bridge
state (``controllers.cpg.BridgeConfig``'s rule, read from contacts rather than the shell IR):
a robot another robot stands on freezes its joints, and walks again after ``BRIDGE_EXIT``
control steps without one on its back.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Sequence, Union

import jax
import mujoco
import numpy as np

from mjxswarm.config import check_int, check_instance, check_range
from mjxswarm.evo.controllers.cpg import BridgeConfig
from mjxswarm.evo.controllers.gaits import OscillatorConfig, oscillator_angles
from mjxswarm.sim import arenas, robot, scene
from mjxswarm.sim.physics import Env, PhysicsConfig
from mjxswarm.sim.robot import yaw_quat

SCENARIOS = (
  'onto',
  'alone',
  'platform',
  'up-platform',
  'stones-2',
  'stones-4',
  'stones-6',
  'on-stones-2',
  'on-stones-4',
  'on-stones-6',
  'walking-2',
  'walking-4',
  'walking-6',
  'walking-10',
  'bridge-4',
  'bridge-6',
  'bridge-10',
)
STONE_SPACING = (0.46, 0.52)
"""Centre distances (m) of two stones side by side: a stone's feet (0.31 m to each side) stay
clear of its neighbour's shell.  With a carapace the stones stand 0.01-0.07 m further apart than
its width, so the plates nearly touch."""
GAITS = ('tripod', 'bound')
BRIDGE_EXIT = BridgeConfig().exit_steps
"""Control steps without a robot on its back that end a `bridge-K` robot's bridge state (the
Ch3 controller's ``BridgeConfig.exit_steps``)."""
SHELL_TOP = robot.STAND_HEIGHT + 0.055
"""Height (m) of a standing stone's shell top (and of its carapace's top)."""
ON_STONES_Z = SHELL_TOP + 0.12
"""Torso height (m) above which a level climber (up axis z > 0.9) stands on the stones' backs
(there: 0.365 m; with its feet on the floor at most 0.22 m, level)."""


@dataclasses.dataclass(frozen=True)
class ClimbGait:
  """A scripted gait as joint set-points, with torso-pitch feedback on the stance legs.

  Each leg's swing set-point is ``swing · sin φ``; its lift set-point is
  ``lift_up · min(1, sharp · cos φ)`` while the foot swings forward (cos φ > 0) and
  ``lift_stance + k_pitch · pitch · (+1 front, 0 middle, -1 rear)`` while it pushes back,
  so a nose-up torso folds the front legs and extends the rear ones; past ``pitch_limit``
  (rad) nose-up the swings and the front legs' lift shrink to 0 (the climber stops pushing
  itself over backwards) and come back as the nose drops.  ``kind='tripod'``
  alternates the two tripods (``robot.TRIPODS``); ``'bound'`` moves the left and right legs
  of a pair together, front and rear pairs against the middle pair.
  """

  kind: str = 'tripod'
  swing: float = 0.6
  lift_up: float = 1.2
  lift_stance: float = -0.3
  freq: float = 0.75
  k_pitch: float = 0.0
  sharp: float = 1.0
  pitch_limit: float = math.inf
  max_speed: float = 10.0

  def __post_init__(self):
    if self.kind not in GAITS:
      raise ValueError(f'ClimbGait.kind={self.kind!r}; allowed: {list(GAITS)}')
    for name in ('swing', 'lift_up', 'freq', 'sharp', 'max_speed'):
      v = getattr(self, name)
      if not (math.isfinite(v) and v > 0):
        raise ValueError(f'ClimbGait.{name}={v!r}; must be finite and > 0')
    if not self.pitch_limit > 0:
      raise ValueError(f'ClimbGait.pitch_limit={self.pitch_limit!r}; must be > 0 (inf: no limit)')
    for name in ('lift_stance', 'k_pitch'):
      if not math.isfinite(getattr(self, name)):
        raise ValueError(f'ClimbGait.{name}={getattr(self, name)!r}; must be finite')

  def setpoints(self, t: float, pitch: float) -> np.ndarray:
    """(12,) joint set-points (rad) in controller order at time ``t`` (s)."""
    out = np.zeros(len(robot.JOINTS))
    ease = min(1.0, max(0.0, 1.0 - pitch / self.pitch_limit))
    for k, leg in enumerate(robot.LEGS):
      if self.kind == 'tripod':
        half = 0.0 if leg in robot.TRIPODS[0] else math.pi
      else:
        half = math.pi if leg[1] == 'm' else 0.0
      phi = 2 * math.pi * self.freq * t + half
      c = math.cos(phi)
      along = {'f': 1.0, 'm': 0.0, 'r': -1.0}[leg[1]]
      up = self.lift_up * (ease if leg[1] == 'f' else 1.0)
      out[2 * k] = ease * self.swing * math.sin(phi)
      out[2 * k + 1] = up * min(1.0, self.sharp * c) if c > 0 else self.lift_stance + self.k_pitch * pitch * along
    return out


@dataclasses.dataclass(frozen=True)
class OscillatorGait:
  """The Ch3 controller's largest walking gait as set-points: every joint follows the tripod
  oscillator (Fig 3.4) scaled by ``scale``, the perceptron output it is multiplied by.

  With constant outputs ``y`` the Ch3 controller's velocity commands ``y · oscillator(t)``
  integrate to ``y · q(t)`` (:func:`~mjxswarm.evo.controllers.gaits.oscillator_angles`); at
  ``|y| = 1`` (the bound of tanh) that is the widest such gait.  No pitch feedback.
  """

  oscillator: OscillatorConfig = OscillatorConfig()
  scale: float = 1.0

  def __post_init__(self):
    check_instance('OscillatorGait', 'oscillator', self.oscillator, OscillatorConfig)
    check_range('OscillatorGait', 'scale', self.scale, -1.0, 1.0, note=' (a tanh output)')

  @property
  def max_speed(self) -> float:
    return self.oscillator.max_joint_speed

  def setpoints(self, t: float, pitch: float) -> np.ndarray:
    """(12,) joint set-points (rad) in controller order at time ``t`` (s); ``pitch`` unused."""
    return self.scale * np.asarray(_oscillator_angles(self.oscillator, t / self.oscillator.dt))


_oscillator_angles = jax.jit(oscillator_angles, static_argnums=0)
"""The controller's own angle trajectory, one compiled call per control step of a probe."""


Gait = Union[ClimbGait, OscillatorGait]
"""What drives a probe's climber: ``setpoints(t, pitch)`` and ``max_speed``."""


def pitch_of(xmat: np.ndarray) -> float:
  """Nose-up pitch (rad) of a torso from its rotation matrix (front = local +y): the pitch of
  ``sensors.roll_pitch_of`` in numpy, for the C-MuJoCo control loop (no JAX dispatch per step)."""
  return math.asin(float(np.clip(xmat.reshape(3, 3)[2, 1], -1.0, 1.0)))


def walks(name: str) -> bool:
  """Whether scenario ``name``'s stones walk the climber's gait (``walking-K``, ``bridge-K``)
  rather than stand."""
  return name.startswith(('walking-', 'bridge-'))


def bridges(name: str) -> bool:
  """Whether in scenario ``name`` a robot freezes while another stands on it (``bridge-K``)."""
  return name.startswith('bridge-')


def climbs_onto_stones(name: str) -> bool:
  """Whether scenario ``name``'s climber starts on the floor behind stones (``stones-K``,
  ``walking-K``, ``bridge-K``; not ``on-stones-K``, whose climber starts on them)."""
  return name.startswith('stones-') or walks(name)


@dataclasses.dataclass(frozen=True)
class Probe:
  """One scenario's scene: the configured ``MjModel`` and who is who."""

  name: str
  scene: scene.Scene
  model: mujoco.MjModel
  climber: int
  stones: tuple
  x_face: float
  step_height: float

  @property
  def walking(self) -> bool:
    """Whether the stones walk the climber's gait (:func:`walks`)."""
    return walks(self.name)

  @property
  def bridge(self) -> bool:
    """Whether a robot freezes while another stands on it (:func:`bridges`)."""
    return bridges(self.name)

  @functools.cached_property
  def body_owner(self) -> dict:
    """geom id -> robot index, for every robot's body geoms (shell, tail, carapace, ramp)."""
    return {int(g): i for i, geoms in enumerate(self.scene.index.body_geom) for g in geoms}


def build_probe(
  name: str,
  robot_config: robot.RobotConfig = robot.RobotConfig(),
  face: str = 'vertical',
  physics: PhysicsConfig = PhysicsConfig(impl='jax'),
) -> Probe:
  """The scene of scenario ``name`` (``SCENARIOS``) with the Env's physics options."""
  if name not in SCENARIOS:
    raise ValueError(f'scenario={name!r}; allowed: {list(SCENARIOS)}')
  robots = {'onto': 2, 'alone': 1, 'platform': 1, 'up-platform': 1}.get(name) or _stones(name) + 1
  arena = arenas.Flat() if name == 'onto' else arenas.Step(height=0.36, face=face)
  cfg = scene.SceneConfig(
    arena=arena, robots=robots, robot=robot_config, placement=scene.Placement(spacing=1.0, jitter=0.0)
  )
  if name in ('platform', 'up-platform'):
    sc = _platform_scene(cfg, top=SHELL_TOP)
  else:
    sc = scene.build_scene(cfg)
  model = Env(sc, physics).mj_model
  x_face = getattr(arena, 'x_face', 0.0)
  return Probe(
    name=name,
    scene=sc,
    model=model,
    climber=robots - 1,
    stones=tuple(range(robots - 1)),
    x_face=x_face,
    step_height=getattr(arena, 'height', 0.0),
  )


def _platform_scene(cfg: scene.SceneConfig, top: float) -> scene.Scene:
  """The step arena with a flat box of height ``top`` before the face (an ideal stone)."""
  spec = mujoco.MjSpec()
  spec.compiler.degree = False
  info = arenas.add_arena(spec, cfg.arena)
  x_face = cfg.arena.x_face
  spec.worldbody.add_geom(
    name='platform',
    type=mujoco.mjtGeom.mjGEOM_BOX,
    pos=[x_face - 0.5, 0.0, 0.5 * top],
    size=[0.5, 1.0, 0.5 * top],
    material='step',
    **arenas.WORLD_BITS,
  )
  spec.add_numeric(name='max_contact_points', data=[cfg.budget.resolve(cfg.robots)['contacts']])
  frame = spec.worldbody.add_frame(pos=[0.0, 0.0, robot.STAND_HEIGHT + 0.005])
  spec.attach(robot.robot_spec(cfg.robot), prefix='r0/', frame=frame)
  model = spec.compile()
  return scene.Scene(config=cfg, model=model, index=scene.index_table(model, cfg), info=info)


def _stones(name: str) -> int:
  """Stones of a ``stones-K`` / ``on-stones-K`` / ``walking-K`` / ``bridge-K`` scenario: K, in rows of two."""
  return int(name.rsplit('-', 1)[1])


def _place(probe: Probe, d: mujoco.MjData, i: int, x: float, y: float, z: float, heading: float):
  a = probe.scene.index.root_qpos[i]
  d.qpos[a : a + 7] = [x, y, z] + np.asarray(yaw_quat(heading)).tolist()


def start(probe: Probe, rng: np.random.Generator) -> mujoco.MjData:
  """A randomised start of ``probe``'s scenario (every robot at rest, joints at 0)."""
  d = mujoco.MjData(probe.model)
  z = robot.STAND_HEIGHT + 0.005
  xf = probe.x_face
  # a stone at the face: its front feet (0.29 m ahead of its centre) clear the face
  arena = probe.scene.config.arena
  overhang = (
    probe.step_height / math.tan(math.radians(arena.face_angle))
    if isinstance(arena, arenas.Step) and arena.face == 'acute'
    else 0.0
  )
  at_face = xf - 0.31 - overhang
  heading = lambda s: rng.uniform(-s, s)
  if probe.name == 'onto':
    _place(probe, d, 0, 0.0, 0.0, z, heading(0.2))
    _place(probe, d, 1, -1.0 + rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), z, heading(0.2))
  elif probe.name == 'alone':
    _place(probe, d, 0, xf - 1.0, rng.uniform(-0.3, 0.3), z, heading(0.2))
  elif probe.name == 'platform':
    _place(probe, d, 0, xf - 0.7 + rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 0.2), z + SHELL_TOP, heading(0.2))
  elif probe.name == 'up-platform':  # the box spans x_face - 1 .. x_face
    _place(probe, d, 0, xf - 1.6 + rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 0.2), z, heading(0.2))
  else:
    rows = _stones(probe.name) // 2
    # a ramp reaches this far behind its robot's shell: the row behind stands that much further back
    rc = probe.scene.config.robot
    ramp_dx = rc.ramp * math.cos(robot.RAMP_ANGLE)
    k, x = 0, at_face
    for row in range(rows):
      gap = rng.uniform(0.6, 0.7)  # centre to centre, from the row in front (drawn for row 0 too)
      if row:
        x = x - gap - ramp_dx
      # side by side: a stone's feet (0.31 m to each side) clear its neighbour's shell
      c = rc.carapace
      lo, hi = STONE_SPACING if not c else (2 * c + 0.01, 2 * c + 0.07)
      half_gap = 0.5 * rng.uniform(lo, hi)
      for side in (1, -1):
        _place(probe, d, k, x + rng.uniform(0.0, 0.05), side * half_gap, z, heading(0.1))
        k += 1
    if probe.name.startswith('on-'):
      # standing on the (rear row of) stones, its feet on their shell tops
      x_rear = min(d.qpos[probe.scene.index.root_qpos[i]] for i in probe.stones)
      _place(
        probe,
        d,
        probe.climber,
        x_rear + rng.uniform(-0.1, 0.1),
        rng.uniform(-0.1, 0.1),
        SHELL_TOP + z + 0.015,
        heading(0.2),
      )
    else:
      _place(
        probe,
        d,
        probe.climber,
        # 1.0-1.6 m behind the rear row's centre (and behind its ramp)
        at_face - 1.3 - 0.6 * (rows - 1) - 0.1 * max(0, rows - 2) - rows * ramp_dx + rng.uniform(-0.2, 0.2),
        rng.uniform(-0.1, 0.1),
        z,
        heading(0.2),
      )
  mujoco.mj_forward(probe.model, d)
  return d


def servo_ctrl(
  m: mujoco.MjModel, act: np.ndarray, d: mujoco.MjData, setpoints: np.ndarray, max_speed: float
) -> np.ndarray:
  """Target joint velocities (C MuJoCo ``ctrl`` of actuators ``act``, one robot's, e.g.
  ``scene.index.actuator[i]``) that bring its servo set-points to ``setpoints``."""
  lo, hi = m.actuator_actrange[act].T
  err = np.clip(setpoints, lo, hi) - d.act[m.actuator_actadr[act]]
  return np.clip(err * 30.0, -max_speed, max_speed)


def succeeded(probe: Probe, xyz: np.ndarray, up: np.ndarray) -> bool:
  """Whether a climber torso track (T, 3) reached the scenario's goal, upright there.

  ``up`` (T,) is the z component of the torso's up axis: a robot that lands upside down on
  the step top has not climbed it.  Tracks of several robots, (T, R, 3) and (T, R), succeed
  where any robot's does.
  """
  xyz, up = np.asarray(xyz), np.asarray(up)
  if xyz.ndim == 3:
    return any(succeeded(probe, xyz[:, i], up[:, i]) for i in range(xyz.shape[1]))
  x, z = xyz[:, 0], xyz[:, 2]
  upright = np.asarray(up) > 0.5
  if probe.name == 'onto':
    return bool(((z > 0.30) & (np.abs(x) < 0.3) & upright).any())
  return bool(((x > probe.x_face + 0.3) & (z > probe.step_height + 0.03) & upright).any())


def carried(probe: Probe, d: mujoco.MjData) -> np.ndarray:
  """(robots,) bool: another robot presses down on one's body geoms (shell, tail, carapace):
  a contact above its torso's centre whose normal points up to the other robot within 45° of
  vertical -- a robot stands or lies on its back (a neighbour's plate edge touching from the
  side, or a plate this robot's own slid onto, does not count)."""
  ix, body = probe.scene.index, probe.body_owner
  out = np.zeros(len(ix.torso_body), bool)
  for c in d.contact[: d.ncon]:
    # the contact normal points from geom1 to geom2: up from robot i's geom to the other's
    for a, b, sign in ((c.geom1, c.geom2, 1.0), (c.geom2, c.geom1, -1.0)):
      i = body.get(int(a))
      if (
        i is not None
        and ix.geom_robot[b] not in (-1, i)
        and c.pos[2] > d.xpos[ix.torso_body[i], 2]
        and sign * c.frame[2] > 0.7
      ):
        out[i] = True
  return out


def diverged(d: mujoco.MjData) -> bool:
  """Whether C MuJoCo met a NaN/Inf or huge value in ``d`` (it then resets the state, so a
  finite ``qpos`` alone does not show it)."""
  bad = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQPOS)
  return any(d.warning[w].number > 0 for w in bad)


def attempt(probe: Probe, gait: Gait, seed: int, steps: int = 600, record: bool = False) -> dict:
  """One randomised attempt: the climber walks ``gait`` for ``steps`` control steps (30 Hz).

  ``record``: also return ``qpos`` (steps, nq), the scene's positions after each control step
  (for :func:`mjxswarm.analysis.video.rollout_frames` on ``probe.scene``).  ``flipped``,
  ``z_max`` and ``x_max`` are the climber's; in a ``walking-K`` scenario ``ok`` is any robot's
  climb, ``climbed`` counts the robots that reached the step top and ``stones_flipped`` the
  stones that turned over.  ``on_stones``: the climber stood level on the stones' backs at some
  step (torso above ``ON_STONES_Z``, up axis z > 0.9)."""
  rng = np.random.default_rng(seed)
  d = start(probe, rng)
  m, ix = probe.model, probe.scene.index
  torsos = np.asarray(ix.torso_body)
  hold = np.zeros(len(robot.JOINTS))
  # walking stones: each its own phase of the gait (a time offset within one period)
  period = 1.0 / (gait.oscillator.freq if isinstance(gait, OscillatorGait) else gait.freq)
  offset = rng.uniform(0.0, period, len(probe.stones)) if probe.walking else None
  substeps = int(round((1.0 / 30.0) / m.opt.timestep))
  track, up, qpos = [], [], []
  quiet = np.full(len(torsos), BRIDGE_EXIT)  # control steps since a robot was last on one's back
  bridged = np.zeros(len(torsos), int)
  for k in range(steps):
    for j, i in enumerate(probe.stones):
      sp = hold if offset is None else gait.setpoints(k / 30.0 + offset[j], pitch_of(d.xmat[torsos[i]]))
      d.ctrl[ix.actuator[i]] = servo_ctrl(m, ix.actuator[i], d, sp, gait.max_speed)
    sp = gait.setpoints(k / 30.0, pitch_of(d.xmat[torsos[probe.climber]]))
    d.ctrl[ix.actuator[probe.climber]] = servo_ctrl(m, ix.actuator[probe.climber], d, sp, gait.max_speed)
    if probe.bridge:  # the bridge state: no joint motion while a robot is on one's back
      quiet = np.where(carried(probe, d), 0, quiet + 1)
      frozen = quiet < BRIDGE_EXIT
      bridged += frozen
      for i in np.flatnonzero(frozen):
        d.ctrl[ix.actuator[i]] = 0.0
    for _ in range(substeps):
      mujoco.mj_step(m, d)
    # C MuJoCo resets the state after a divergence (finite again): its warning counter says so
    if not np.isfinite(d.qpos).all() or diverged(d):
      flipped = bool(len(up) and (np.asarray(up)[:, probe.climber] < 0).any())
      return dict(ok=False, nonfinite=True, flipped=flipped, z_max=float('nan'))
    track.append(d.xpos[torsos].copy())
    up.append(d.xmat[torsos][:, 8].copy())
    if record:
      qpos.append(d.qpos.copy())
  track, up = np.asarray(track), np.asarray(up)
  c = probe.climber
  # walking stones: every robot's track counts; standing stones: the climber's alone
  up_top = [succeeded(probe, track[:, i], up[:, i]) for i in (range(track.shape[1]) if probe.walking else [c])]
  out = dict(
    ok=any(up_top),
    nonfinite=False,
    flipped=bool((up[:, c] < 0).any()),
    z_max=float(track[:, c, 2].max()),
    x_max=float(track[:, c, 0].max()),
    on_stones=bool(((track[:, c, 2] > ON_STONES_Z) & (up[:, c] > 0.9)).any()),
  )
  if probe.walking:
    out['climbed'] = sum(up_top)
    out['stones_flipped'] = int((up[:, list(probe.stones)] < 0).any(axis=0).sum())
  if probe.bridge:
    out['bridge_steps'] = int(bridged.sum())
  if record:
    out['qpos'] = np.asarray(qpos)
  return out


def gait_grid(kind: str = 'tripod') -> Sequence[ClimbGait]:
  """The gait settings a feasibility sweep tries (72 per kind)."""
  out = []
  for swing in (0.5, 0.7):
    for lift_up in (0.9, 1.2, 1.4):
      for lift_stance in (-0.5, -0.2):
        for freq in (0.75, 1.25):
          for k_pitch in (0.0, 1.5, 3.0):
            out.append(
              ClimbGait(kind=kind, swing=swing, lift_up=lift_up, lift_stance=lift_stance, freq=freq, k_pitch=k_pitch)
            )
  return out


def gait_sample(kind: str = 'tripod', every: int = 1) -> Sequence[ClimbGait]:
  """Every ``every``-th gait of ``gait_grid(kind)`` in a fixed shuffled order, so that a
  sub-sample covers each grid axis (a plain stride of 3 or 6 would keep one ``k_pitch``)."""
  check_int('gait_sample', 'every', every)
  grid = gait_grid(kind)
  order = np.random.default_rng(0).permutation(len(grid))[::every]
  return [grid[i] for i in sorted(order)]


def tally(name: str, runs: Sequence[Sequence[dict]]) -> dict:
  """Counts over ``runs`` (one list of :func:`attempt` results per gait) of scenario ``name``:
  attempts, successes, the climber's flips, NaNs, the best gait's successes; with stones also
  the attempts that put the climber on their backs; with walking stones the robots that got up
  and the stones that turned over; with the bridge state the robot-steps spent in it.  The
  per-robot counts leave out attempts that went non-finite (they stopped early)."""
  flat = [r for rs in runs for r in rs]
  finite = [r for r in flat if not r['nonfinite']]
  out = dict(
    scenario=name,
    attempts=len(flat),
    succeeded=sum(r['ok'] for r in flat),
    flipped=sum(r['flipped'] for r in flat),
    nonfinite=len(flat) - len(finite),
    best_gait_successes=max(sum(r['ok'] for r in rs) for rs in runs),
  )
  out['fraction'] = out['succeeded'] / out['attempts']
  columns = (
    (climbs_onto_stones, 'climber_on_stones', 'on_stones'),
    (walks, 'robots_climbed', 'climbed'),
    (walks, 'stones_flipped', 'stones_flipped'),
    (bridges, 'bridge_steps', 'bridge_steps'),
  )
  for applies, column, key in columns:
    if applies(name):
      out[column] = sum(r[key] for r in finite)
  return out


def feasibility(probe: Probe, gaits: Sequence[Gait], seeds: Sequence[int], steps: int = 600) -> dict:
  """Every gait × seed attempt of ``probe``, counted by :func:`tally`."""
  runs = [[attempt(probe, g, s, steps) for s in seeds] for g in gaits]
  return dict(tally(probe.name, runs), seeds=len(seeds))
