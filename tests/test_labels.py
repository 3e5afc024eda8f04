"""The report's column headers: the paper's symbols or words, with the unit."""

import pandas as pd
import pytest

from gearwalk.presentation.labels import header
from gearwalk.presentation.report import table_data


@pytest.mark.parametrize("column,want", [
    ("K_p", "K_p [MPa]"), ("K_I", "K_I [MPa/s]"), ("K_D", "K_D [MPa·s]"),
    ("x_f", "x_f [m]"), ("lambda_max", "λ_max [rad]"), ("x_f_change_pct", "x_f change [%]"),
    ("lambda_improvement_pct", "λ_max improvement [%]"), ("lambda_max_wet", "λ_max wet [rad]"),
    ("x_f_icy", "x_f icy [m]"), ("worst_lambda_max", "worst λ_max [rad]"),
    ("objective_reduction_pct", "objective reduction [%]"), ("wall_s", "wall time [s]"),
    (("lambda_max", "dry 0.5 m/s"), "λ_max dry 0.5 m/s [rad]"), (("design", ""), "design"),
    ("A: targets met", "A: targets met"), ("groups_met", "groups met"),
])
def test_header(column, want):
    assert header(column) == want


def test_table_data_shows_headers_in_words_and_keeps_the_values():
    df = pd.DataFrame({"case": ["feedback"], "K_p": [105.0], "lambda_improvement_pct": [1.35]})
    td = table_data(df)
    assert td["head"] == ["case", "K_p [MPa]", "λ_max improvement [%]"]
    assert td["rows"] == [["feedback", "105.0", "1.350"]]
    assert not any("_pct" in h for h in td["head"])
