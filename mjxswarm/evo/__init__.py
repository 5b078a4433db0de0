"""Evolution: controllers (``controllers``), the GA and (μ,λ)-ES (``strategies``), the
thesis's fitness functions (``fitness``) and the jitted evolution program with its run
driver (``evolve``).  Built on ``mjxswarm.sim``; never imports ``mjxswarm.rl``."""
