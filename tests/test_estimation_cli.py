"""``seasnake-edu estimate``: the tables' layout with spread and the in-shape column,
``--duration``, the figures and their page, and the in-shape rule on constructed inputs.

Runs are tiny (1-2 s trials, 2 seeds): the numbers are not the report's, the structure is.
"""

import numpy as np
import pytest

from seasnake_edu.cli import main
from seasnake_edu.cli.estimate import compute, print_tables
from seasnake_edu.estimation import experiments as E
from seasnake_edu.estimation.report import load_trials

CELL = r"\d+\.\d ± \d+\.\d"


def _row(out, label):
    return next(ln for ln in out.splitlines() if ln.startswith(label + " "))


def test_tables_command_prints_spread_report_and_shape(capsys):
    argv = ["estimate", "tables", "--tables", "4.5", "--duration", "1", "--seeds", "2"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "Table 4.5: SSUKF Performance - Corrupted IMU Data" in out
    assert "mean ± sd over 2 trial(s)" in out and "in shape" in out
    assert "mixed seed 0, mixed seed 1" in out
    import re

    for label, report in (
        ("Outlier Detection OFF", "6.7 / 4.7 / 30.7"),
        ("Outlier Detection ON", "3.3 / 3.8 / 12.4"),
        ("Baseline (Clean Data)", "3.2 / 3.8 / 10.9"),
    ):
        line = _row(out, label)
        assert len(re.findall(CELL, line)) == 3, line
        assert report in line
    assert _row(out, "Baseline (Clean Data)").rstrip().endswith("reference row")
    verdict = _row(out, "Outlier Detection ON").split("12.4", 1)[1].strip()
    assert verdict.startswith(("yes", "no: ")) and "(vs Baseline (Clean Data))" in verdict
    assert E.SHAPE_RULE in out


def test_duration_is_honoured_for_simulator_trials():
    trials = load_trials("simulator", duration=1.0, seeds=1, error_floor="none")
    assert trials[0].source == "simulator" and trials[0].n_steps == 50
    assert abs(trials[0].duration - 1.0) < 1e-9
    lines = []
    rows = print_tables("4.4", source="simulator", duration=1.0, n_trials=1, out=lines.append,
                        error_floor="none")  # fmt: skip
    assert "1 simulator trial(s) of 1 s: mixed seed 0." in lines
    assert [r.label for r in rows["4.4"]] == ["Baseline", "Missing 4 Modules"]
    assert rows["4.4"][0].ours.shape == (1, 3)


def test_alternate_virtual_chassis_is_shown_as_not_computed():
    lines = []
    rows = print_tables("4.6", duration=1.0, n_trials=2, out=lines.append)["4.6"]
    alt = rows[-1]
    assert alt.label == "Alternate Virtual Chassis" and alt.ours is None
    assert alt.report == (3.1, 3.6, 10.8) and "Appendix A" in alt.why
    text = "\n".join(lines)
    assert "Appendix A" in _row(text, "Alternate Virtual Chassis")


@pytest.mark.slow  # five figures: about 8 s of CPU
def test_figures_write_pngs_and_a_page(tmp_path):
    _, figures, page = compute("figures", duration=1.0, seeds=2, out=tmp_path, echo=lambda s: 0)
    assert [f.number for f in figures] == ["4.7", "4.9", "B.8", "B.9", "B.10"]
    for f in figures:
        assert f.path.is_file() and f.path.read_bytes()[:4] == b"\x89PNG"
        assert f.why == "yes" or f.why.startswith("no: ")
    text = page.read_text()
    for f in figures:
        assert f"![Fig. {f.number}, ours]({f.path.name})" in text and f.report in text
    # the actuator's figures are deterministic and in shape
    assert {f.number: f.in_shape for f in figures[2:]} == {"B.8": True, "B.9": True, "B.10": True}


def test_unknown_table_and_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="4.1"):
        print_tables("9.9", duration=1.0, n_trials=1, out=lambda s: None)
    with pytest.raises(ValueError, match="seeds"):
        load_trials("synthetic", duration=1.0, seeds=0)
    with pytest.raises(ValueError, match="error floor"):
        load_trials("simulator", duration=1.0, seeds=1, error_floor="vicon")


# ---------------------------------------------------------------- the in-shape rule


def test_report_change_uses_the_ratio():
    assert E.report_change((4.0, 4.3, 59.1), (3.2, 3.8, 10.9)) == ("alike", "alike", "worse")
    assert E.report_change((1.0, 13.0, 5.0), (2.0, 10.0, 5.0)) == ("better", "worse", "alike")


def test_our_change_needs_ratio_and_a_difference_beyond_the_spread():
    ref = np.array([[1.0, 1.0, 10.0], [1.1, 1.0, 10.0], [0.9, 1.0, 10.0], [1.0, 1.0, 10.0]])
    # roll doubled in every trial: worse; pitch 1.2x: below the ratio; yaw 1.5x on average
    # but from one trial only (+20 deg once): within the spread
    row = ref * [2.0, 1.2, 1.0] + [[0, 0, 20], [0, 0, 0], [0, 0, 0], [0, 0, 0]]
    assert E.our_change(row, ref) == ("worse", "alike", "alike")
    assert E.our_change(ref, row) == ("better", "alike", "alike")
    # the same yaw change in every trial is beyond the spread
    steady = ref * [1.0, 1.0, 1.5]
    assert E.our_change(steady, ref) == ("alike", "alike", "worse")
    # one trial: no spread, the ratio alone
    assert E.our_change(row[:1], ref[:1]) == ("worse", "alike", "worse")
    with pytest.raises(ValueError, match="n_trials, 3"):
        E.our_change(row[:, :2], ref[:, :2])


def test_shape_verdict_names_the_axes_that_differ():
    assert E.shape_verdict(("alike",) * 3, ("alike",) * 3) == (True, "yes")
    ok, why = E.shape_verdict(("alike", "worse", "worse"), ("alike", "alike", "better"))
    assert not ok and why == "no: pitch alike (report worse), yaw better (report worse)"


def test_table_report_compares_each_row_with_its_reference():
    class Fake(E.Experiments):
        def rows(self, table, **kw):
            base = np.array([[3.0, 4.0, 10.0], [3.2, 3.8, 12.0], [3.1, 3.9, 11.0]])
            if table == "4.1":
                return {"EKF": base, "UKF": base, "SSUKF": base}
            if table == "4.2":  # yaw three times worse in every trial, as the report's
                return {"EKF": base * [1, 1, 3], "UKF": base, "SSUKF": base * [1, 1, 3]}
            raise AssertionError(table)

    ex = Fake([object()])
    rows = E.table_report(ex, "4.2")
    assert [r.reference for r in rows] == ["Table 4.1 EKF", "Table 4.1 UKF", "Table 4.1 SSUKF"]
    assert [r.in_shape for r in rows] == [True, False, True]
    assert rows[1].why == "no: yaw alike (report worse)"
    np.testing.assert_allclose(rows[0].spread, np.std(rows[0].ours, axis=0, ddof=1))


def test_synthetic_trials_with_friction_and_moving_noise():
    # `estimate tables --synthetic moving`: the world motion from friction and the noise that
    # grows with the rate, against the earlier trials of the same seed.
    from seasnake_edu.datasets import MOVING_NOISE, synthetic_trial

    moving = load_trials("synthetic", duration=0.5, seeds=1, synthetic="moving")[0]
    assert moving.info["world_motion"] == "friction"
    same = synthetic_trial(
        "mixed", seed=0, duration=0.5, world_motion="friction", noise=MOVING_NOISE
    )
    np.testing.assert_array_equal(moving.accelerometer, same.accelerometer)
    earlier = load_trials("synthetic", duration=0.5, seeds=1)[0]
    assert earlier.info.get("world_motion", "prescribed") == "prescribed"
    with pytest.raises(ValueError, match="synthetic must be one of"):
        load_trials("synthetic", duration=0.5, seeds=1, synthetic="friction")


def _constructed_row(label, in_shape):
    ours = np.array([[1.0, 2.0, 3.0], [1.5, 2.5, 3.5]])
    why = "yes" if in_shape else "no: pitch worse (report alike)"
    return E.Row(label, ours, (4.0, 4.3, 59.1), "Baseline", None, None, in_shape, why)


def test_page_says_why_rows_are_not_in_shape(tmp_path):
    from seasnake_edu.estimation import report as R

    rows = {
        "4.4": [
            E.Row("Baseline", np.ones((2, 3)), None, None, None, None, None, "reference row"),
            _constructed_row("Missing 4 Modules", False),
        ],
        "4.3": [_constructed_row("25% Missing", True), _constructed_row("Made Up", False)],
    }
    text = R.write_page(tmp_path, [], rows, [], "simulator").read_text()
    cause = R.NOT_IN_SHAPE_CAUSES["4.4", "Missing 4 Modules"]
    assert f"- **Missing 4 Modules**: {cause}" in text
    assert "- **Made Up**: no cause measured yet." in text
    assert "**25% Missing**" not in text and "**Baseline**" not in text  # in shape, reference
    # causes measured on the simulator are not offered for other trials
    other = R.write_page(tmp_path, [], rows, [], "synthetic").read_text()
    assert cause not in other and "not measured for synthetic trials" in other
    assert "Why not" not in R.write_page(tmp_path, [], rows, []).read_text()
    assert text.count(R.WHY_NOT) == 2  # one heading under each table with a row not in shape


def test_every_cause_names_a_table_row_or_figure():
    from seasnake_edu.estimation import report as R

    figures = {"Fig. 4.7", "Fig. 4.9"}
    for table, label in R.NOT_IN_SHAPE_CAUSES:
        if table in figures:
            assert label == "*"
            continue
        assert table in R.TITLES, table
        labels = E.REPORT_FIG_4_9 if table == "4.9" else E.REPORT[table]
        assert label == "*" or label in labels, (table, label)
