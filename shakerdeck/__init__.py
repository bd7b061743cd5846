"""shakerdeck: LAMMPS/LIGGGHTS simulations of horizontally shaken granular material (cgs units)."""

__version__ = "0.1.0"
