"""Identification of the unpublished model parts from all of the paper's evidence.

A *form* is a choice of the model-form options (:mod:`gearwalk.definitions.parameters`, e.g.
``controller_start``, ``lag``, ``b_scale``, integrator limits) with some unpublished values
fixed and others free within physically argued bounds. A form is fitted (:func:`identify`)
and then scored on four groups of the paper's evidence, each reported on its own:

- A, the 28 design -> response targets of Tables 2 and 4-7 and the Table 7 trend
  (:mod:`.targets`, :func:`score`);
- B, the 50 statements: Section 3.3's references, Section 5.1.4's amplitude limits, every
  published design feasible under the paper's own constraints (:func:`secondary_table`,
  :func:`statements_summary`);
- C, Table 3: contributions from a Latin hypercube on the candidate model, per column
  Spearman against the paper's (:func:`table3_evidence`);
- D, Fig. 6: the baseline's dominant torque and gear-walk frequencies (:func:`fig6_evidence`).

The forms are ranked by the groups they meet (A must hold), the study's model becomes the
form that meets the most (:func:`gather`), and an ensemble of admissible calibrations
carries the spread of each conclusion (:mod:`.ensemble`).

Modules: :mod:`.targets` (the published evidence), :mod:`.forms` (forms and results),
:mod:`.scoring` (the groups), :mod:`.fitting` (screening and least squares),
:mod:`.ensemble`, :mod:`.ranking`.
"""

from .ensemble import EnsembleStudy, ensemble_study, select_ensemble
from .fitting import identify, refine_more, tradeoff
from .forms import Form, FormResult, fixed_form, fixed_inertias
from .ranking import Gathered, gather, group_rows, parameter_set_of
from .scoring import (
           GROUP_LIMITS,
           evaluate_groups,
           evaluate_values,
           fig6_evidence,
           groups_met,
           score,
           statements_summary,
           table3_evidence,
)
from .targets import (
           DEFAULT_TOLERANCES,
           FAILED_J,
           RATIO_PAPER,
           SECTION33,
           SECTION514,
           TABLE2_QUANTITIES,
           published_designs,
           residual_table,
           secondary_table,
)

__all__ = ["published_designs", "DEFAULT_TOLERANCES", "Form", "FormResult", "score",
           "residual_table", "secondary_table", "identify", "evaluate_values", "FAILED_J",
           "fixed_inertias", "fixed_form", "select_ensemble", "ensemble_study", "gather",
           "refine_more", "tradeoff", "EnsembleStudy", "Gathered", "GROUP_LIMITS", "evaluate_groups",
           "fig6_evidence", "groups_met", "statements_summary", "table3_evidence",
           "group_rows", "parameter_set_of", "RATIO_PAPER", "SECTION33", "SECTION514", "TABLE2_QUANTITIES"]
