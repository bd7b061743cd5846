"""``shakerdeck crosscheck``: engines and time steps compared as paired ensembles of independent seeds.

Every seed's initial data (``initial.data``, made from the spec and the seed) is shared by all the variants
(engine, time step, reference sub-steps) of that seed, so a variant's paired difference from the first variant
has a smaller spread than either; the spread over seeds gives its standard error. Modules: ``variants`` (the
``--variant`` options), ``plan`` (the points: a study folder), ``observables`` (what is compared, read from a
point's analysis and dump), ``paired`` (the statistics), ``report`` (``crosscheck.json``, ``.md``, ``.png``),
``runner`` (``run_crosscheck``).
"""
