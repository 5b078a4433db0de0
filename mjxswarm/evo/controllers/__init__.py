"""Robot controllers: one parameter set shared by a swarm, recurrent state per robot.

Four controllers share one interface (:class:`Controller`):

* ``'elman'`` -- the Elman recurrent network of Ch4 §4.2.1 (Fig 4.3) and Ch5 §5.2.1
  (Fig 5.4): one recurrent hidden layer plus direct input->output connections, no biases,
  ``h_t = act(W_in x_t + W_rec h_{t-1})``, ``y_t = act_out(W_out h_t + W_direct x_t)``.
  56-64-14 has 9360 weights (Ch4 §4.2.2), 55-32-14 has 4002 (Ch5 §5.2.1).
* ``'mlp'`` -- a plain feed-forward network with biases (carry unused); the shape of the
  Ch7 policy body (Fig 7.3), for evolution or as a baseline.
* ``'cpg'`` -- the Ch3 §3.2.1 controller (Fig 3.4): a 56->14 perceptron whose 12 joint
  outputs multiply a hand-tuned tripod-gait oscillator, inside a finite-state machine with
  a walking and a bridge state; Ch3 §3.2.4 settings A-D are :func:`ch3_setting`.
* ``'sine'`` -- an open-loop sine gait with an evolvable frequency and per-joint amplitude,
  phase and offset (ours; the built-in ``demo`` experiment's controller).

The robot axis is an array axis: ``apply(params, carry, obs (robots, n_in), t)`` runs the
network on every robot at once (flax ``Dense`` maps over leading axes) and returns
``(action (robots, n_out), carry)``.  An action is 12 joint target velocities in [-1, 1]
(controller order of ``robot.JOINTS``) and 2 raw LED values (the physics layer switches an
LED on when its value is > 0.5, Ch5 §5.2.1).

Genome <-> params is ``jax.flatten_util.ravel_pytree``: ``flatten(params) -> (n,)`` and
``unflatten(genome (n,)) -> params`` are pure, so ``jax.vmap(unflatten)`` turns a
``(pop, n)`` population into stacked params.  The genome order is ravel_pytree's (layer
names sorted alphabetically, each kernel row-major (in, out)).

Activations: the thesis names none for its networks (Ch2 §2.1 lists sigmoid, tanh, ReLU as
the usual choices).  We use tanh everywhere (ours): it keeps joint commands in [-1, 1]
without clipping and lets an LED output cross 0.5 both ways.

Modules: ``base`` (the interface, action layout, IR indices, genome codec), ``networks``
(Elman, MLP), ``gaits`` (the tripod oscillator, the sine gait), ``cpg`` (Ch3's controller and
settings); this package holds the registry (:func:`make_controller`) and re-exports them.
"""

from __future__ import annotations

from typing import Any, Union

from mjxswarm.evo.controllers.base import (  # noqa: F401  (the package's public names)
  ACTIVATIONS,
  IR_CHANNELS,
  IR_OFFSET,
  N_ACTION,
  Controller,
  build_config,
  ir_index,
  switch_values,
)
from mjxswarm.evo.controllers.cpg import (  # noqa: F401
  BridgeConfig,
  Ch3Setting,
  CpgCarry,
  CpgConfig,
  Perceptron,
  bridge_trigger,
  ch3_setting,
  fsm_step,
  make_cpg,
)
from mjxswarm.evo.controllers.gaits import (  # noqa: F401
  OscillatorConfig,
  SineCarry,
  SineConfig,
  SineGait,
  make_sine,
  oscillator,
  oscillator_angles,
  sine_gait,
  sine_genome,
  tripod_sine,
)
from mjxswarm.evo.controllers.networks import (  # noqa: F401
  ElmanCarry,
  ElmanConfig,
  ElmanNet,
  MlpConfig,
  MlpNet,
  NoCarry,
  make_elman,
  make_mlp,
)


# ---------------------------------------------------------------------------- registry
_REGISTRY = {
  'elman': (ElmanConfig, make_elman),
  'mlp': (MlpConfig, make_mlp),
  'cpg': (CpgConfig, make_cpg),
  'sine': (SineConfig, make_sine),
}
CONTROLLERS = tuple(_REGISTRY)
"""Controller names :func:`make_controller` builds."""


ControllerConfig = Union[ElmanConfig, MlpConfig, CpgConfig, SineConfig]


def make_controller(spec: Union[str, ControllerConfig], **fields: Any) -> Controller:
  """The one controller constructor: a registry name and config fields
  (``make_controller('elman', n_in=55, n_hidden=32)``, Ch5's 55-32-14), or a config object
  (``make_controller(ch3_setting('B').controller)``, no fields then)."""
  if isinstance(spec, str):
    if spec not in _REGISTRY:
      raise ValueError(f'make_controller name={spec!r}; allowed: {sorted(_REGISTRY)}')
    cls, factory = _REGISTRY[spec]
    return factory(build_config(cls, fields))
  for cls, factory in _REGISTRY.values():
    if type(spec) is cls:  # pylint: disable=unidiomatic-typecheck
      if fields:
        raise ValueError(
          f'make_controller: fields {sorted(fields)} given with a config object; use dataclasses.replace on the config'
        )
      return factory(spec)
  raise ValueError(
    f'make_controller spec={spec!r}; allowed: a name in {sorted(_REGISTRY)} or a config of type '
    f'{[cls.__name__ for cls, _ in _REGISTRY.values()]}'
  )
