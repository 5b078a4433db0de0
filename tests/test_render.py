"""Rendering: the picture shows the robot, and the LEDs follow the controller's switches."""
import jax
import jax.numpy as jp
import pytest

from mjxswarm.sim import arenas, physics, render, scene


@pytest.fixture(scope='module')
def frames():
  render.choose_gl_backend()
  import mujoco
  env = physics.Env(scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=1)),
                    physics.PhysicsConfig(impl='jax'))
  try:
    r = render.SwarmRenderer(env, width=320, height=240)
  except Exception as e:  # no EGL/OSMesa on this machine: say so, do not pass silently
    pytest.skip(f'no offscreen OpenGL here ({type(e).__name__}: {e})')
  state = jax.jit(env.reset)(jax.random.key(0))
  with r:
    on = r.frame(state.replace(leds=jp.array([[True, False]])), camera='track:0')
    off = r.frame(state.replace(leds=jp.array([[False, False]])), camera='track:0')
  del mujoco
  return on, off


def _count(img, lo, hi):
  img = img.astype(int)
  return int(((img >= lo) & (img <= hi)).all(-1).sum())


def test_robot_is_in_the_picture(frames):
  on, _ = frames
  orange = _count(on, (180, 90, 0), (255, 200, 90))  # the shell's colour, lit
  assert orange > 0.02 * on.shape[0] * on.shape[1]


def test_front_led_lights_only_when_switched_on(frames):
  on, off = frames
  green = lambda img: _count(img, (0, 170, 0), (120, 255, 140))
  assert green(on) > 20
  assert green(off) < green(on) / 5
