"""The layout of the ``manifest.json`` that ``generate`` writes: its schema number (read by
:mod:`shakerdeck.rundir.manifest`, which also reads the older layouts).

Schema 2 stores each fact once: the inputs in ``spec`` (the resolved spec), the quantities derived from them in
``derived``, and in the other blocks only what neither holds (the configuration's counts, the flat walls' planes,
the dump's file and columns, versions, hashes). Schema 1 (files without ``manifest_schema``) also held copies:
``physics`` (the spec's material and drive, ``derived.B``), ``drive``, ``timestep``, ``phases``, ``dimension``,
``shakerdeck_version`` and parts of ``container``, ``walls``, ``slab``, ``dump`` and ``restart``.
"""

MANIFEST_FILE = "manifest.json"
MANIFEST_SCHEMA = 2
