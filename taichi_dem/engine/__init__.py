"""The engine: the DEM on Taichi fields, knowing nothing of silos or output files.

It owns the Taichi value types (``types``), the particle state (``state``), the box and its
periodic axes (``domain``), the pair-orientation rule (``pairs``), the neighbour list
(``neighbors``) and the memory reordering (``reorder``), the contact sub-models and law
(``contact_models``, ``contact_law``), the walls' device contacts (``walls``), the force
kernels (``forces``), the integrator (``integrator``), the backend choice (``backend``,
``devices``) and the ``Engine`` that composes them (``core``). It may import
taichi_dem.model only.
"""
