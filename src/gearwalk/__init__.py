"""gearwalk: reproducible gear-walk suppression study (model, criteria, DOE, optimisation)."""

from . import _cache  # noqa: F401  (must precede every compiled module)

from .performance import CRITERIA, criteria, stft_amplitude
from .parameters import PARAMETERS, ParameterError, default_parameters, resolve
from .simulation import COLUMNS, STATUS, SimulationResult, simulate, simulate_batch
from . import sets


def plot(results, labels=None, path=None, title=None):
    """Overlay runs in Fig. 4's panels (:func:`gearwalk.plotting.plot_runs`)."""
    from .plotting import plot_runs

    return plot_runs(results, labels, path, title)

__version__ = "0.1.0"

__all__ = ["CRITERIA", "COLUMNS", "PARAMETERS", "STATUS", "ParameterError",
           "SimulationResult", "criteria", "default_parameters", "plot", "resolve", "sets",
           "simulate", "simulate_batch", "stft_amplitude", "__version__"]
