"""Frame sources (the simulated rig; real cameras later) and the rig's cameras."""
