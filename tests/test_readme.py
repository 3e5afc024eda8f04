"""The README's and docs' result numbers are the results' (written by python -m gearwalk readme)."""

from pathlib import Path

import pytest

from gearwalk.io import read_json
from gearwalk.presentation import readme

ROOT = Path(__file__).resolve().parents[1]
SUMMARY = ROOT / "docs" / "study_summary.json"  # the paper study's summary, committed
FILES = [ROOT / f for f in readme.FILES]


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_result_blocks_are_written_from_the_study_summary(path):
    summary = read_json(SUMMARY)
    have = readme.blocks(path.read_text())
    assert have, f"{path.name} has no results blocks"
    want = readme.render(summary)
    for name, text in have.items():
        assert text == want[name], f"{path.name}: block {name} differs from {SUMMARY.name}"


def test_committed_summary_is_the_results_when_they_exist():
    # where the paper study has been run here, its summary is the committed one (refresh
    # with: cp results/report/summary.json docs/study_summary.json; python -m gearwalk readme)
    res = ROOT / "results" / "report" / "summary.json"
    if not res.exists():
        pytest.skip("no results/ here (a clean clone): the committed summary is checked above")
    ours, committed = read_json(res), read_json(SUMMARY)
    for timing in ("job_time_s", "elapsed_s"):  # the run's times, not its results
        ours.pop(timing, None)
        committed.pop(timing, None)
    assert ours == committed


def test_blocks_round_trip(tmp_path):
    summary = read_json(SUMMARY)
    f = tmp_path / "R.md"
    f.write_text("x\n<!-- results:baseline -->\nold\n<!-- /results:baseline -->\ny\n")
    assert readme.update(f, summary)
    assert readme.blocks(f.read_text())["baseline"] == readme.render(summary)["baseline"]
    assert not readme.update(f, summary)  # idempotent
