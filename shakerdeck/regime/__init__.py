"""``shakerdeck map``: a regime map — a grid of two knobs from a spec, run as one ordinary sweep, analysed, its
regime boundary (where the wall-band u_y changes sign) located and refined, tabulated and drawn; and the collapse of
several maps' boundaries against Γ, Aω/√(gL) and A/d̄.

Modules: ``axes`` (``--x`` / ``--y`` / ``--hold`` → canonical keys, values, the drive of a point), ``plan`` (the
grid, the refinement rounds, the seeds of the boundary points), ``folder`` (the map folder: ``map.json`` and the
sweep of its points, which grows round by round), ``boundary`` (sign changes, zero crossings, the zero line,
``boundary.csv``), ``table`` (``map.csv``, ``map.md``), ``figure`` (``map.png``, ``collapse.png``), ``runner``
(:func:`run_map`, :func:`collapse`).
"""
