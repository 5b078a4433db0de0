"""Falls and flips: no robot is launched by the physics.

An upside-down robot flailing its legs was thrown at 3.6 m/s to 0.86 m.  The cause was the
constraint solver stopping unconverged: with Newton's 3 iterations, a step in which several
feet strike the floor at once (a leg swung at up to 20 rad/s is first seen up to
v*dt = 4 m/s * 1/60 s deep) came out with foot forces several times the converged ones:
up to 11.7 J more energy, and 1.5 m/s more upward speed, than the converged step from the
same state.  ``PhysicsConfig`` now defaults to Newton 5/5.

C MuJoCo on ``Env.mj_model`` (the scene model with the Env's physics options), so each
case is cheap; one MJX (JAX backend) test steps the hard states the C rollouts found.
Every pose is derived from whatever ``build_scene`` makes (no leg positions here).

Bounds (measured on the hexapod with the 0.22 m lift links, Newton 3/5 and 5/5):

* Passive drops (zero command: the servos hold the joints) upside down, on the side, on
  end and tilted, the lowest point 0.1-0.5 m above the floor, 4 s each.
  - Energy (kinetic + potential) never exceeds the energy at release by more than
    ``PASSIVE_GAIN`` = 0.05 J (2 mm of the 2.7 kg robot's height): contacts and joint
    damping only take energy out.  Measured: never above it (the first step of the fall
    is 0.036 J below, the semi-implicit integrator's offset m g^2 dt^2 / 2).
  - After the first contact the centre of mass never moves up faster than
    ``BOUNCE`` = 0.5 of the impact speed sqrt(2 g h): MuJoCo's contacts are critically
    damped, a landing robot rocks but does not bounce (measured: at most 0.28).
  - Penetration: at most ``v_impact * dt + LANDING_SLACK`` (5 mm) in the first 0.1 s after
    the first contact, and ``REST_PEN`` = 2 mm over the last second (measured at rest:
    0.3-0.4 mm).  A contact is found only once the geoms overlap, so at dt = 1/60 s a body
    falling at v is first seen up to v*dt deep (23 mm after a 0.1 m drop, 40 mm after
    0.3 m; measured 12-32 mm, always within v*dt) whatever the contact's stiffness; what
    the contact must do is stop it there, not let it sink on.  A few millimetres during
    an impact would take a far smaller dt.  (A robot dropped on its side or end then tips
    over; those later impacts count for the energy and bounce bounds only.)
* Flailing (upside down, on its side, tilted; dropped from 5 cm; commands new at random
  every control step or full speed with random signs held for 3 steps), at every physics
  step: the step's energy exceeds the converged step's from the same state by at most
  ``SPURIOUS_GAIN`` = 1.5 J and its upward centre-of-mass speed by at most ``SPURIOUS_VZ`` =
  0.4 m/s.  Measured over 600 such runs of 2.5 s: Newton 3/5 up to 11.7 J and 1.5 m/s in
  one step (28 % of the runs over these bounds, 14 of the 48 here), 4/5 up to 4.5 J (1.8 %
  over), 5/5 at most 0.94 J and 0.26 m/s (none over), 6/5 0.37 J and 0.15 m/s.  1.5 J is
  the work of lifting the robot by 6 cm.  Its own push-off is real: legs driven at full
  speed against the floor throw it up at up to 1.8 m/s under Newton 5/5 or 6/5, so the
  end-to-end bound ``MAX_VZ`` = 2.5 m/s only catches launches like the reported one.
"""
from __future__ import annotations

import copy
import math

import mujoco
import numpy as np
import pytest

from mjxswarm.sim import arenas, physics, scene

PASSIVE_GAIN = 0.05   # J
BOUNCE = 0.5          # upward COM speed after first contact / impact speed
LANDING_SLACK = 0.005  # m beyond v_impact * dt
REST_PEN = 0.002      # m
SPURIOUS_GAIN = 1.5   # J per physics step, vs the converged step
SPURIOUS_VZ = 0.4     # m/s per physics step, vs the converged step
MAX_VZ = 2.5          # m/s, end to end
SETTLE = 4.0          # s of a passive drop; the last second counts as rest
G = 9.81

# Body-frame rotations of the robot's start pose: (axis, angle).  Turning it over about its
# x axis gives the same pose as about its y axis up to a turn about the vertical, which the
# flat floor cannot tell apart, so one upside-down case covers both.
ORIENTATIONS = {
    'upside_down': ((0.0, 1.0, 0.0), math.pi),
    'side': ((0.0, 1.0, 0.0), 0.5 * math.pi),      # about the long axis: on its side
    'on_end': ((1.0, 0.0, 0.0), 0.5 * math.pi),    # nose up, on its tail
    'tilted': ((1.0, 1.0, 0.0), 2.5),              # mostly upside down, one corner first
}


# ------------------------------------------------------------------------------ helpers
class Drop:
  """One robot on the flat floor, C MuJoCo on the Env's configured model (energy enabled)."""

  def __init__(self, config: physics.PhysicsConfig = physics.PhysicsConfig(impl='jax')):
    self.scene = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=1))
    env = physics.Env(self.scene, config)
    self.env_model, self.mjx_model = env.mj_model, env.model
    self.m = copy.copy(env.mj_model)
    self.m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    self.converged = copy.copy(self.m)
    self.converged.opt.iterations = 100
    self.converged.opt.ls_iterations = 50
    self.converged.opt.tolerance = 1e-10
    ix = self.scene.index
    self.qadr, self.dof = int(ix.root_qpos[0]), int(ix.root_dof[0])
    self.body = int(ix.torso_body[0])
    self.act = ix.actuator[0]
    self.geoms = [int(g) for g in list(ix.body_geom[0]) + list(ix.foot_geom[0])]
    self.floor = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_GEOM, 'floor')
    self.substeps = round(physics.CONTROL_DT / self.m.opt.timestep)

  def place(self, orientation: str, height: float) -> mujoco.MjData:
    """The robot at rest, joints 0, turned by ``orientation``, its lowest collision point
    ``height`` above the floor."""
    d = mujoco.MjData(self.m)
    axis, angle = ORIENTATIONS[orientation]
    axis = np.asarray(axis) / np.linalg.norm(axis)
    turn = np.r_[math.cos(angle / 2), math.sin(angle / 2) * axis]
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, self.m.qpos0[self.qadr + 3:self.qadr + 7], turn)
    d.qpos[self.qadr + 2] = 1.0
    d.qpos[self.qadr + 3:self.qadr + 7] = quat
    mujoco.mj_forward(self.m, d)
    d.qpos[self.qadr + 2] += height - self.clearance(d)
    mujoco.mj_forward(self.m, d)
    return d

  def clearance(self, d) -> float:
    """Signed distance from the robot's collision geoms to the floor (m)."""
    fromto = np.zeros(6)
    return min(mujoco.mj_geomDistance(self.m, d, g, self.floor, 10.0, fromto) for g in self.geoms)

  def energy(self, model, d) -> float:
    mujoco.mj_forward(model, d)  # mj_step leaves d.energy at the step's start
    return float(d.energy[0] + d.energy[1])

  def com_vz(self, model, d) -> float:
    mujoco.mj_subtreeVel(model, d)
    return float(d.subtree_linvel[self.body, 2])

  @staticmethod
  def penetration(d) -> float:
    return max(0.0, -float(d.contact.dist[:d.ncon].min())) if d.ncon else 0.0


def _commands(style: str, seed: int):
  """Target joint speeds (12,) per control step: 'random' (new every step) or 'held' (full
  speed, random signs, 80 % of the joints, held for 3 control steps)."""
  rng = np.random.default_rng(seed)
  held = np.zeros(12)
  def command(k, speed):
    nonlocal held
    if style == 'random':
      return rng.uniform(-speed, speed, 12)
    if k % 3 == 0:
      held = speed * rng.choice([-1.0, 1.0], 12) * (rng.uniform(size=12) < 0.8)
    return held
  return command


@pytest.fixture(scope='module')
def drop():
  return Drop()


# -------------------------------------------------------------------------- passive drops
@pytest.mark.parametrize('orientation', sorted(ORIENTATIONS))
def test_passive_drop_gains_no_energy_and_does_not_bounce_or_sink(drop, orientation):
  m, dt = drop.m, drop.m.opt.timestep
  first_impact = round(0.1 / dt)  # steps after the first contact that count as the impact
  for height in (0.1, 0.2, 0.3, 0.5):
    d = drop.place(orientation, height)
    e0 = drop.energy(m, d)
    v_impact = math.sqrt(2 * G * height)
    e_max, vz_up, impact_pen, rest_pen, first = -np.inf, -np.inf, 0.0, 0.0, None
    steps = round(SETTLE / dt)
    for k in range(steps):
      mujoco.mj_step(m, d)
      e_max = max(e_max, drop.energy(m, d))
      if first is None and d.ncon:
        first = k
      if first is not None:
        vz_up = max(vz_up, drop.com_vz(m, d))
        if k - first < first_impact:
          impact_pen = max(impact_pen, drop.penetration(d))
      if k >= steps - round(1.0 / dt):
        rest_pen = max(rest_pen, drop.penetration(d))
    case = f'{orientation} from {height} m'
    assert first is not None, f'{case}: never landed'
    assert e_max - e0 <= PASSIVE_GAIN, f'{case}: energy rose {e_max - e0:.3f} J above its start'
    assert vz_up <= BOUNCE * v_impact, (
        f'{case}: thrown up at {vz_up:.2f} m/s (impact {v_impact:.2f})')
    assert impact_pen <= v_impact * dt + LANDING_SLACK, (
        f'{case}: {impact_pen * 1e3:.1f} mm deep on impact (one step of the fall: '
        f'{v_impact * dt * 1e3:.1f} mm)')
    assert np.abs(d.qvel[drop.dof:drop.dof + 6]).max() < 0.01, f'{case}: still moving'
    assert rest_pen <= REST_PEN, f'{case}: {rest_pen * 1e3:.1f} mm deep at rest'


# ---------------------------------------------------------------------------- flailing
FLAILING = [(orientation, style, seed) for orientation in ('upside_down', 'side', 'tilted')
            for style in ('random', 'held') for seed in range(8)]


def _flail(drop, orientation, style, seed, seconds=2.5):
  """Rolls out a flailing robot, probing every physics step against the converged step from
  the same state.  Returns (worst spurious energy, worst spurious COM vz, max COM vz after
  the first contact, hard states): spurious = this step minus the converged one; the hard
  states (full integration states) are those whose converged step needed >= 4 Newton
  iterations."""
  m, mc = drop.m, drop.converged
  speed = float(m.actuator_ctrlrange[drop.act, 1].max())
  command = _commands(style, seed)
  d = drop.place(orientation, 0.05)
  ref = mujoco.MjData(m)
  spec = mujoco.mjtState.mjSTATE_INTEGRATION
  state = np.zeros(mujoco.mj_stateSize(m, spec))
  worst_e, worst_vz, vz_up, touched, hard = -np.inf, -np.inf, -np.inf, False, []
  for k in range(round(seconds / m.opt.timestep)):
    if k % drop.substeps == 0:
      d.ctrl[drop.act] = command(k // drop.substeps, speed)
    mujoco.mj_getState(m, d, state, spec)
    mujoco.mj_setState(mc, ref, state, spec)
    mujoco.mj_step(mc, ref)
    niter = int(ref.solver_niter[0])
    e_ref, vz_ref = drop.energy(mc, ref), drop.com_vz(mc, ref)
    mujoco.mj_step(m, d)
    e, vz = drop.energy(m, d), drop.com_vz(m, d)
    touched |= d.ncon > 0
    if touched:
      vz_up = max(vz_up, vz)
    worst_e, worst_vz = max(worst_e, e - e_ref), max(worst_vz, vz - vz_ref)
    if niter >= 4:
      hard.append((niter, state.copy(), e_ref))
  return worst_e, worst_vz, vz_up, hard


@pytest.fixture(scope='module')
def flailing(drop):
  """{case: _flail(...)} for every case of FLAILING (about 2 s)."""
  return {case: _flail(drop, *case) for case in FLAILING}


def test_flailing_robot_gains_no_energy_from_the_solver(flailing):
  """Per physics step, against the converged solve from the same state (module docstring)."""
  failures = []
  for (orientation, style, seed), (worst_e, worst_vz, vz_up, _) in flailing.items():
    if worst_e > SPURIOUS_GAIN or worst_vz > SPURIOUS_VZ or vz_up > MAX_VZ:
      failures.append(f'{orientation}/{style}/{seed}: +{worst_e:.2f} J, +{worst_vz:.2f} m/s '
                      f'in one step; COM up at {vz_up:.2f} m/s')
  assert not failures, 'the solver throws robots:\n' + '\n'.join(failures)


# --------------------------------------------------------------------------------- MJX
def test_mjx_jax_steps_from_hard_states_gain_no_energy(drop, flailing):
  """MJX's JAX backend, with the model ``Env`` puts on the device, steps the states of the
  flailing runs whose converged C step needed >= 5 Newton iterations (about 150); none may
  come out with more than ``SPURIOUS_GAIN`` over the converged C step (Newton 3/5: up to
  4.6 J on these states).  About 20 s, nearly all of it compiling the step."""
  import jax
  from mujoco import mjx

  hard = [h for run in flailing.values() for h in run[3] if h[0] >= 5]
  assert len(hard) >= 20, (
      f'{len(hard)} hard steps: the flailing cases no longer exercise the solver')
  m, spec = drop.env_model, mujoco.mjtState.mjSTATE_INTEGRATION
  step = jax.jit(mjx.step)
  d = mujoco.MjData(m)
  gains = []
  for _, state, e_ref in hard:
    mujoco.mj_setState(m, d, state, spec)
    mujoco.mj_forward(m, d)
    out = mjx.get_data(m, jax.device_get(step(drop.mjx_model, mjx.put_data(m, d, impl='jax'))))
    gains.append(drop.energy(drop.m, out) - e_ref)
  worst = int(np.argmax(gains))
  assert gains[worst] <= SPURIOUS_GAIN, (
      f'MJX steps gained up to {gains[worst]:.2f} J over the converged step '
      f'({sum(g > SPURIOUS_GAIN for g in gains)} of {len(gains)} hard states)')
