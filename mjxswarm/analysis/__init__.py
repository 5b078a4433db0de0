"""Analysis of swarms and robots: swarm metrics (``swarm_metrics``: clusters, ellipses)
and the scripted climbing probes (``climbing``)."""
