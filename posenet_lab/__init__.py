"""posenet_lab: learned visual ego-motion of fast drones over planar scenes (Xu & de Croon, ICRA 2021)."""

__version__ = "0.1.0"
