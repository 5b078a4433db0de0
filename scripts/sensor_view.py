"""A top-down picture of the camera kernel: robot 0's sectors (lit where the kernel says an
LED is seen) over the robots, their headings and their LEDs (filled = on).

  python scripts/sensor_view.py --layout ch7 --out docs/img/camera_sectors.png
"""

import argparse
import math

import jax
import jax.numpy as jp
import mujoco
import numpy as np
from mujoco import mjx

from mjxswarm.sim import arenas, robot, scene, sensors


def main():
  p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
  p.add_argument('--layout', default='ch7')
  p.add_argument('--robots', type=int, default=8)
  p.add_argument('--seed', type=int, default=2)
  p.add_argument('--out', required=True)
  args = p.parse_args()
  import matplotlib

  matplotlib.use('Agg')
  import matplotlib.pyplot as plt
  from matplotlib.patches import Wedge

  n = args.robots
  sc = scene.build_scene(scene.SceneConfig(arena=arenas.Flat(), robots=n))
  cfg = sensors.SensorConfig(args.layout)
  s = sensors.Sensors(sc, cfg)
  rng = np.random.default_rng(args.seed)
  d = mujoco.MjData(sc.model)
  heads = rng.uniform(-math.pi, math.pi, n)
  heads[0] = 0.0
  for i in range(n):
    a = sc.index.root_qpos[i]
    r = 0.0 if i == 0 else rng.uniform(0.8, cfg.camera.range * 1.1)
    b = 0.0 if i == 0 else rng.uniform(-1.3, 1.3)
    yaw = heads[i] - math.pi / 2
    d.qpos[a : a + 7] = [
      r * math.cos(b),
      r * math.sin(b),
      robot.STAND_HEIGHT,
      math.cos(yaw / 2),
      0,
      0,
      math.sin(yaw / 2),
    ]
  mujoco.mj_forward(sc.model, d)
  leds = rng.random((n, 2)) < 0.7
  cam = np.asarray(jax.jit(s.camera)(mjx.put_data(sc.model, d, impl='jax'), jp.asarray(leds)))[0]
  fig, ax = plt.subplots(figsize=(6.5, 5.5))
  c = cfg.camera
  fov = c.fov_deg
  width = fov / c.sectors
  for ring in range(c.radial_bins):
    r0, r1 = ring * c.range / c.radial_bins, (ring + 1) * c.range / c.radial_bins
    for k in range(c.sectors):
      # sector 0 is the rightmost: bearings from -fov/2 (right) to +fov/2 (left) about +x
      th0 = -fov / 2 + k * width
      lit = cam[ring, k]
      colour = (
        (1, 0.2, 0.2, 0.35)
        if lit[1] and not lit[0]
        else (0.1, 0.8, 0.2, 0.35)
        if lit[0] and not lit[1]
        else (0.9, 0.8, 0.1, 0.45)
        if lit.all()
        else (0.85, 0.85, 0.85, 0.25)
      )
      ax.add_patch(Wedge((0, 0), r1, th0, th0 + width, width=r1 - r0, facecolor=colour, edgecolor='0.5'))
  for i in range(n):
    pos = d.xpos[sc.index.torso_body[i]][:2]
    f = d.xmat[sc.index.torso_body[i]].reshape(3, 3)[:2, 1]
    ax.arrow(pos[0], pos[1], 0.3 * f[0], 0.3 * f[1], head_width=0.08, color='k')
    for k, col in enumerate(('green', 'red')):
      lp = d.site_xpos[sc.index.led_site[i, k]][:2]
      ax.scatter(lp[0], lp[1], s=40, facecolors=col if leds[i, k] else 'none', edgecolors=col, zorder=3)
    ax.annotate(str(i), pos + 0.1)
  ax.set_aspect('equal')
  ax.set_title(f'{args.layout} camera of robot 0 (green: front LED seen, red: rear, yellow: both)', fontsize=9)
  ax.set_xlabel('x (m)')
  ax.set_ylabel('y (m)')
  fig.tight_layout()
  fig.savefig(args.out, dpi=110)
  print(args.out, cam.reshape(-1, 2).tolist())


if __name__ == '__main__':
  main()
