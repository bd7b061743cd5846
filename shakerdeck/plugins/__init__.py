"""Directory of the compiled LAMMPS plugin (``*plugin.so``)."""
