"""Analysis of evolved and trained controllers (thesis Ch3–Ch7 re-evaluations, flexibility
tests and figures), on tidy tables (``table``):

* ``evaluate``: re-evaluation of controllers × conditions × K fresh placements in few
  compiled programs (``reevaluate``, ``Reevaluator``, ``reevaluate_policy`` for PPO);
* ``stats``: Kruskal–Wallis, pairwise Mann–Whitney U with corrections and effect sizes,
  tests against a reference condition (Table 3.3 counts), correlations (scipy.stats);
* ``figures``: learning curves, box plots with significance brackets, measurement factors
  over time; ``maps`` and ``outline``: robot paths and heat maps over the arena's footprint;
  ``plotting``: what the figures share;
* ``video``: mp4 / GIF of a recorded rollout;
* ``torso``, ``climbing``: torso paths and attitude of a recording; the scripted climbing
  probes.

``mjxswarm analyze`` (the package ``mjxswarm.analyze``: ``common``, ``evaluating``,
``recordings``, ``report``) is the command line of this layer.
"""
