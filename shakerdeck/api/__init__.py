"""The public Python API of shakerdeck, re-exported by the package itself (``import shakerdeck as sd``).

It sits above the pipeline's stages and below the CLI (``docs/ARCHITECTURE.md``): each function wraps the stage
that does the work, with the CLI's checks and one-line errors (:class:`UserError`), and the CLI's commands
call it. Modules: ``spec`` (:class:`Spec`, :func:`load_spec`), ``runs`` (:func:`generate`, :class:`RunFolder`),
``results`` (:func:`analyze`, :class:`Analysis`, :class:`SweepAnalysis`), ``sweeps`` (:func:`sweep`,
:class:`Sweep`), ``studies`` (:func:`study`, :func:`reproduce`), ``checks`` (:func:`lint`), ``tools`` (:func:`movie`,
:func:`map`, :func:`crosscheck`, :func:`validate`, :func:`restitution`, :func:`plugin_path`); :func:`set_progress`
switches every progress bar off. Each call leaves ``os.environ``, the warnings filters and the working directory
as it found them. Names and
signatures listed in ``__all__`` are the contract (``tests/api/api_signatures.txt``).
"""

from shakerdeck.animation.encode import Written
from shakerdeck.api._frames import furnish
from shakerdeck.api._html import dress
from shakerdeck.api._state import set_progress
from shakerdeck.api.checks import lint
from shakerdeck.api.results import Analysis, SweepAnalysis, analyze, analyze_dumps
from shakerdeck.api.runs import RunError, RunFolder, RunStatus, generate, open_run
from shakerdeck.api.spec import Spec, load_spec
from shakerdeck.api.studies import reproduce, study
from shakerdeck.api.sweeps import Sweep, open_sweep, sweep
from shakerdeck.api.tools import crosscheck, map, movie, plugin_path, restitution, validate
from shakerdeck.campaigns.batch import PointStatus, Submission
from shakerdeck.comparison.runner import CrosscheckOutcome
from shakerdeck.deckcheck.finding import Finding, Severity
from shakerdeck.errors import UserError
from shakerdeck.regime.runner import MapOutcome
from shakerdeck.reproduction.orchestrate import Outcome as ReproductionOutcome
from shakerdeck.resources import examples_dir
from shakerdeck.run.outcome import RunOutcome
from shakerdeck.studies.runner import StudyOutcome

# the stages' outcomes, as the API hands them back, shown as a table in a notebook; the campaigns' tables as
# DataFrames
dress([RunOutcome, Submission, PointStatus, Written, StudyOutcome, CrosscheckOutcome, MapOutcome, ReproductionOutcome])
furnish([StudyOutcome, CrosscheckOutcome, MapOutcome, ReproductionOutcome])

__all__ = [
    "Analysis",
    "Finding",
    "PointStatus",
    "RunError",
    "RunFolder",
    "RunOutcome",
    "RunStatus",
    "Severity",
    "Spec",
    "Submission",
    "Sweep",
    "SweepAnalysis",
    "UserError",
    "analyze",
    "analyze_dumps",
    "crosscheck",
    "examples_dir",
    "generate",
    "lint",
    "load_spec",
    "map",
    "movie",
    "open_run",
    "open_sweep",
    "plugin_path",
    "reproduce",
    "restitution",
    "set_progress",
    "study",
    "sweep",
    "validate",
]
