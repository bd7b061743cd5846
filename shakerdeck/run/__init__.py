"""Running a run folder: in-process LAMMPS, mpiexec lmp, liggghts, the reference integrator."""
