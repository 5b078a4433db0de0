"""Simulation: the robot (``robot``), arenas (``arenas``), scenes of N robots (``scene``),
batched MJX physics (``physics``), the thesis's sensors (``sensors``) and pictures
(``render``).  Imports nothing above it."""
