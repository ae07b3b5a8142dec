"""The runtime: builds a robot (real devices or the simulator) and ticks its tree."""
