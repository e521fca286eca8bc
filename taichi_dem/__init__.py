"""taichi_dem: a Discrete Element Method engine on Taichi for vibration-induced
granular capillarity (see ../shared/PHYSICS.md for the model)."""

__version__ = "0.1.0"
