"""Spec -> deck: particle geometry, data file, rendered LAMMPS/LIGGGHTS decks, deck parsing."""
