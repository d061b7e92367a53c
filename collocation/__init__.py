"""Direct-collocation engine: define an optimal-control problem, transcribe it, solve it with Ipopt.

It knows nothing about gait: see ``problems`` for models and gait problems.
"""
import os

# One BLAS/OpenMP thread unless the user chose otherwise: MUMPS's small sparse factorizations
# gain nothing from threads here and lose up to 2x wall time when the cores are busy.
for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
from .errors import AccuracyWarning, CollocationError, ProblemDefinitionError, SolveError, SolveInterrupted
from .problem import OCP
from .progress import ConsoleProgress, Progress
from .refinement import estimate_error
from .solution import Solution
from .solve import refine, solve, transcribe
from .transcriptions import SCHEMES, get_transcription

__all__ = ["OCP", "solve", "transcribe", "Solution", "CollocationError", "ProblemDefinitionError",
           "SolveError", "SolveInterrupted", "AccuracyWarning", "Progress", "ConsoleProgress", "SCHEMES", "get_transcription", "refine", "estimate_error"]
