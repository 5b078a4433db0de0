"""Analysis of robots and swarms: the scripted climbing probes (``climbing``)."""
