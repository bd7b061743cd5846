"""Cross-checks of LAMMPS against restitution theory and the reference integrator."""
