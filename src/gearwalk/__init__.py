"""gearwalk: the gear-walk suppression study (model, criteria, DOE, optimisation), as a library.

The package is a stack of layers, each importing only from the layers below it (the
import-linter contract in ``pyproject.toml``; ``docs/architecture.md``):

1. ``gearwalk.core``: errors, the compile cache, bounds, progress, formatting, determinism;
2. ``gearwalk.definitions``: the parameters, the registry of columns and statuses, the
   criteria, units, the paper's numbers;
3. ``gearwalk.io``: result files (digests, provenance, units);
4. ``gearwalk.sets``: the named parameter sets;
5. ``gearwalk.kernel``: the compiled model, controller stages, integrator and time loop;
6. ``gearwalk.simulation`` and ``gearwalk.runplots``: the simulation API, per-run figures;
7. ``gearwalk.analysis``: sampling, sensitivity, GSA, optimisation, NSGA-II, robustness,
   validation;
8. ``gearwalk.identification``: the unpublished parts fitted to the evidence;
9. ``gearwalk.presentation``: the study's figures, verdicts, report and README blocks;
10. ``gearwalk.app``: the config checks and the command line.

The names below are the public API: ``gearwalk.simulate()`` runs the study's baseline.
"""

from . import sets
from .core import cache  # noqa: F401  (configures numba's cache before any kernel)
from .core.version import __version__
from .definitions.criteria import CRITERIA
from .definitions.parameters import PARAMETERS, ParameterError, default_parameters
from .definitions.registry import COLUMNS, STATUS
from .kernel.criteria import stft_amplitude
from .sets import resolve
from .presentation.study import compare, load_study
from .simulation import SimulationResult, criteria, simulate, simulate_batch


def plot(results, labels=None, path=None, title=None, ax=None, quantity="lambda"):
    """Overlay runs in Fig. 4's panels (:func:`gearwalk.runplots.plot_runs`); returns the
    figure."""
    from .runplots import plot_runs

    return plot_runs(results, labels, path, title, ax=ax, quantity=quantity)


__all__ = ["CRITERIA", "COLUMNS", "PARAMETERS", "STATUS", "ParameterError",
           "SimulationResult", "compare", "criteria", "default_parameters", "load_study",
           "plot", "resolve", "sets", "simulate", "simulate_batch", "stft_amplitude",
           "__version__"]
