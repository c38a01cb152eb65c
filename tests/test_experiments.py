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


def test_unknown_experiment(tmp_path, capsys):
    assert main(["experiment", "fig9_9", "--out", str(tmp_path)]) == 2
    assert "unknown experiment 'fig9_9'" in capsys.readouterr().err
