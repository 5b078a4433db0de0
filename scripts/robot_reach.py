"""Side view of the hexapod's foot reach (xml/README.md): the envelope of a front foot over the
joint ranges of `wide` and `narrow`, drawn next to a standing robot (the climber's stepping
stone) and, for a climber lying on a pair of stones, next to the 0.36 m step.

  python scripts/robot_reach.py --out docs/img/robot_reach.png
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt
import mujoco
import numpy as np
from matplotlib.patches import FancyBboxPatch, Polygon
from scipy.spatial import ConvexHull

from mjxswarm.sim import arenas, robot, scene


def front_foot_envelope(joint_range: str, leg: str = 'lf', n: int = 25) -> np.ndarray:
  """(K, 3) foot-centre positions relative to the torso centre (front = +y) over the ranges."""
  s = scene.build_scene(
    scene.SceneConfig(arena=arenas.Flat(), robots=1, robot=robot.RobotConfig(joint_range=joint_range))
  )
  m, ix = s.model, s.index
  d = mujoco.MjData(m)
  a = ix.root_qpos[0]
  d.qpos[a : a + 7] = [0, 0, 0, 1, 0, 0, 0]  # robot frame = world frame
  k = robot.LEGS.index(leg)
  qs, ql = m.jnt_qposadr[ix.joint[0][2 * k]], m.jnt_qposadr[ix.joint[0][2 * k + 1]]
  (s_lo, s_hi), (l_lo, l_hi) = m.jnt_range[ix.joint[0][2 * k]], m.jnt_range[ix.joint[0][2 * k + 1]]
  pts = []
  for sw in np.linspace(s_lo, s_hi, n):
    for li in np.linspace(l_lo, l_hi, n):
      d.qpos[qs], d.qpos[ql] = sw, li
      mujoco.mj_kinematics(m, d)
      pts.append(d.geom_xpos[ix.foot_geom[0][k]].copy())
  return np.asarray(pts)


def _body(ax, y0, z0, color, label=None):
  """Side profile of a robot whose torso centre is at (y0, z0): shell, tail."""
  ax.add_patch(
    FancyBboxPatch(
      (y0 - 0.2, z0 - 0.055),
      0.4,
      0.11,
      boxstyle='round,pad=0,rounding_size=0.055',
      fc=color,
      ec='k',
      lw=0.8,
      alpha=0.9,
      label=label,
    )
  )
  ax.plot([y0 - 0.2, y0 - 0.34], [z0 - 0.01, z0 - 0.07], color=color, lw=6, solid_capstyle='round', alpha=0.9)


def main(argv=None):
  p = argparse.ArgumentParser(description=__doc__)
  p.add_argument('--out', required=True)
  a = p.parse_args(argv)
  env = {r: front_foot_envelope(r) for r in ('wide', 'narrow')}
  fig, axes = plt.subplots(1, 2, figsize=(11, 3.3))
  z_stand = robot.STAND_HEIGHT
  for ax, (title, zc, scene_kind) in zip(
    axes,
    [
      ('climber behind a standing robot (stone)', z_stand, 'stone'),
      ('climber lying on a pair of stones at the 0.36 m step', 0.21 + 0.055, 'step'),
    ],
  ):
    ax.axhline(0, color='0.3', lw=1)
    if scene_kind == 'stone':
      y_stone = 0.255 + 0.37 + 0.02
      _body(ax, y_stone, z_stand, '#c8a060', 'stone robot')
      ax.axhline(0.21, color='#c8a060', ls=':', lw=1)
      ax.text(y_stone + 0.26, 0.215, "stone's shell top 0.21 m", fontsize=8, va='bottom')
    else:
      y_face = 0.255 + 0.01
      ax.add_patch(Polygon([[y_face, 0], [1.0, 0], [1.0, 0.36], [y_face, 0.36]], fc='#9aa6ba', ec='k', lw=0.8))
      ax.text(y_face + 0.05, 0.37, 'step top 0.36 m', fontsize=8, va='bottom')
      ax.add_patch(
        FancyBboxPatch(
          (-0.255, 0.10),
          0.51,
          0.11,
          boxstyle='round,pad=0,rounding_size=0.055',
          fc='#c8a060',
          ec='k',
          lw=0.8,
          alpha=0.6,
          label='stones (side by side)',
        )
      )
    _body(ax, 0.0, zc, '#e0902a', 'climber')
    for r, col in (('wide', 'tab:blue'), ('narrow', 'tab:green')):
      e = env[r]
      pts = np.stack([e[:, 1], e[:, 2] + zc], 1)
      hull = ConvexHull(pts)
      ax.add_patch(
        Polygon(pts[hull.vertices], fc=col, alpha=0.18, ec=col, lw=1.2, label=f'front-foot centre reach, {r} ranges')
      )
    ax.plot([0.17], [zc + 0.03], 'k^', ms=6, label='front hip (swing joint)')
    ax.set_aspect('equal')
    ax.set_xlim(-0.45, 1.05)
    ax.set_ylim(-0.02, 0.5)
    ax.set_xlabel('forward (m)')
    ax.set_ylabel('height above the floor (m)')
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
  axes[0].legend(fontsize=7, loc='upper left')
  fig.tight_layout()
  fig.savefig(a.out, dpi=110)


if __name__ == '__main__':
  main()
