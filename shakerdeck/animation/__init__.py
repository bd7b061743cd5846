"""``shakerdeck movie``: the grains of a run folder's dumps drawn as discs of their true radii, frame by frame
(GIF, MP4 or one PNG).

:mod:`scene` finds the dump and everything fixed over a movie (drive, walls, view), :mod:`selection` picks the
frames (``--cycles``, ``--every``, ``--frame``), :mod:`draw` draws one frame, :mod:`encode` writes the files.
Lengths cm, times s, velocities cm/s.
"""

from shakerdeck.animation.encode import make_movie, make_still

__all__ = ["make_movie", "make_still"]
