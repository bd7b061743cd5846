"""``shakerdeck study``: one knob at a time from a spec, its points run as one ordinary sweep, and a table and a
picture of what each knob does to the flow.

Modules: ``knobs`` (``--vary`` / ``--at`` options → canonical keys and values), ``plan`` (the points),
``folder`` (the study folder: ``study.json`` and the sweep of its points), ``results`` (each point's analysis),
``table`` (``study.csv``, ``study.md``), ``figure`` (``study.png``), ``runner`` (:func:`run_study`, the whole).
"""
