"""gearwalk: reproducible gear-walk suppression study (model, criteria, DOE, optimisation)."""

from . import _cache  # noqa: F401  (must precede every compiled module)

from .performance import CRITERIA, criteria, stft_amplitude
from .parameters import PARAMETERS, ParameterError, default_parameters, resolve
from .simulation import COLUMNS, STATUS, SimulationResult, simulate, simulate_batch

__version__ = "0.1.0"

__all__ = ["CRITERIA", "COLUMNS", "PARAMETERS", "STATUS", "ParameterError",
           "SimulationResult", "criteria", "default_parameters", "resolve", "simulate",
           "simulate_batch", "stft_amplitude", "__version__"]
