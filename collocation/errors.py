"""Exception and warning types of the toolbox.

Every error caused by user input is a :class:`CollocationError`, so a script can catch one
type. Messages name the variable, parameter, file or column and what was expected.

Which type a bad input raises:

- :class:`ProblemDefinitionError` -- anything handed to the engine (``collocation``): the problem
  (variables, bounds, dynamics, constraints, costs), the options of ``solve``/``refine`` (scheme,
  intervals, mesh, tol, max_iter, hessian, ipopt_options, scaling, refine), the guess, a saved
  solution directory given to ``Solution.load``. The engine checks all of them before it builds
  the NLP (:mod:`collocation.checks`). ``problems`` raises it too for an option of its own
  templates (a scheme, a mesh size, a weight) that it hands on to the engine.
- ``problems.errors.ModelError`` -- a model's parameter or element (a mass, a muscle name, an
  unsupported joint in an .osim file);
- ``problems.errors.DataError`` -- an input file or table (its path, column and time);
- ``problems.errors.AlterationError`` -- a what-if alteration.
- :class:`SolveError` -- the input was valid but the operation cannot be carried out: no C
  compiler for ``jit``, an operation that needs the problem on a solution loaded without it, a
  forward integration that fails. An Ipopt failure is none of these: it is a result.

Not an error: :class:`SolveInterrupted` (a ``KeyboardInterrupt``), raised when Ctrl-C or the
progress callable stops a solve; nothing it interrupted is a result.
"""


class CollocationError(Exception):
    """Base class of every error the toolbox raises on purpose."""


class ProblemDefinitionError(CollocationError, ValueError):
    """An optimal-control problem, its bounds, guesses or options are inconsistent."""


class SolveError(CollocationError, RuntimeError):
    """The NLP could not be built or evaluated (not an Ipopt failure: that is a result)."""


class SolveInterrupted(KeyboardInterrupt):
    """A solve stopped by Ctrl-C (SIGINT) or by its progress callable raising KeyboardInterrupt.

    ``stage``: the stage's name; ``iterations``: Ipopt's iterations done. Caught as a
    KeyboardInterrupt (the scripts exit with status 130), never as a failed solve."""

    def __init__(self, stage: str, iterations: int):
        super().__init__(f"{stage}: interrupted after {iterations} Ipopt iterations")
        self.stage, self.iterations = stage, iterations

    def __reduce__(self):
        return type(self), (self.stage, self.iterations)


class AccuracyWarning(UserWarning):
    """A converged solution whose discretization-error estimate exceeds what was asked for."""
