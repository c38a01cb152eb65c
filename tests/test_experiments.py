"""`gaitsynth experiment`: files written, numbers in the report match results.json."""

import json

from gaitsynth.cli import main


def test_fig5_12_writes_report_results_and_figures(tmp_path, capsys):
    assert main(["experiment", "fig5_12", "--seeds", "2", "--out", str(tmp_path)]) == 0
    folder = tmp_path / "fig5_12"
    res = json.loads((folder / "results.json").read_text())
    report = (folder / "report.md").read_text()
    for case in ("R1 manipulator from the start", "R1 lost at step 500"):
        syn = res[case]["synthesizer"]
        assert 0 <= syn["moving"] <= 2 and syn["violations"] >= 0
        assert f"| {case} | synthesizer | {syn['moving']}/2 | {syn['mean_speed']:.4f} |" in report
    assert (folder / "lost_synth_gait.png").stat().st_size > 1000
    assert (folder / "replay_lost" / "replay.html").exists()
    assert ("agrees" in report) or ("does not agree" in report)


def test_fig5_2_reports_the_fixed_gaits_by_stroke_as_measured(tmp_path, capsys):
    assert main(["experiment", "fig5_2", "--seeds", "2", "--out", str(tmp_path)]) == 0
    folder = tmp_path / "fig5_2"
    res = json.loads((folder / "results.json").read_text())
    report = (folder / "report.md").read_text()
    fixed = res["fixed_by_stroke"]
    assert set(fixed) == {"tripod", "tetrapod", "wave"}
    for gait, row in fixed.items():
        cells = " | ".join(
            f"{row[k]['mean_cm']:.4f} / {row[k]['mean_speed']:.4f}"
            for k in ("4/4", "3/4", "2/4", "1/4")
        )
        assert f"| {gait} | {cells} |" in report
        sm_cells = " | ".join(
            f"{row[k]['mean_sm_margin']:.4f}" for k in ("4/4", "3/4", "2/4", "1/4")
        )
        assert f"| {gait} | {sm_cells} |" in report
        # shorter strokes: slower, and a larger margin (the rearmost stance foot stays
        # further from its PEP)
        speeds = [row[k]["mean_speed"] for k in ("4/4", "3/4", "2/4", "1/4")]
        cms = [row[k]["mean_cm"] for k in ("4/4", "3/4", "2/4", "1/4")]
        assert speeds == sorted(speeds, reverse=True) and cms == sorted(cms)
    assert (
        f"margin-trained gait has the higher Cm, whatever the gait: {res['margin_cm_higher']}/2"
        in report
    )
    assert 0 <= res["mean_tip_x_rose"] <= 4
    for name in ("speed", "margin", "stability"):
        r = res[name]
        assert (
            f"| {r['mean_cm']:.4f} | {r['mean_speed']:.4f} | {r['mean_sm_margin']:.4f} |" in report
        )
        assert 0 <= r["mean_sm_margin"] <= r["mean_cm"] + 1e-12  # Sm is within the front margin


def test_unknown_experiment(tmp_path, capsys):
    assert main(["experiment", "fig9_9", "--out", str(tmp_path)]) == 2
    assert "unknown experiment 'fig9_9'" in capsys.readouterr().err
