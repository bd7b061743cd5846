"""Static checks of LAMMPS/LIGGGHTS decks (ours or hand-written)."""
