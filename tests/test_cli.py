"""The ringside console script: subcommands work, and bad input is one line and exit 1."""

from __future__ import annotations

import subprocess
import sys

from typer.testing import CliRunner

from pipeline.cli import app

runner = CliRunner()


def test_compose_then_ingest(real_dir, tmp_path):
    raw, interim = tmp_path / "raw", tmp_path / "interim"
    result = runner.invoke(app, ["compose", "--a", str(real_dir / "dataset-1_kick_normal_001.bvh"),
                                 "--b", str(real_dir / "dataset-1_punch_normal_001.bvh"),
                                 "--out", str(raw / "t1")])
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["ingest", "--raw", str(raw), "--out", str(interim)])
    assert result.exit_code == 0, result.output
    assert (interim / "frames" / "t1.parquet").exists()


def test_a_params_file_that_does_not_exist_is_an_error_not_a_fallback(tmp_path):
    result = runner.invoke(app, ["ingest", "--raw", str(tmp_path), "--out", str(tmp_path / "i"),
                                 "--params", str(tmp_path / "none.yaml")])
    assert result.exit_code == 1
    assert "none.yaml: params file not found" in result.output


def test_bad_input_is_one_line_and_exit_1(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "compose", "--a", str(bad),
                           "--b", str(bad), "--out", str(tmp_path / "t")],
                          capture_output=True, text=True, env={"COLUMNS": "400", "PATH": ""})
    assert proc.returncode == 1
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert "error:" in lines[0] and "line 4" in lines[0] and "OFFSET" in lines[0]
    assert "Traceback" not in proc.stderr


def test_bad_take_is_reported_in_the_summary_and_the_rest_goes_on(real_dir, tmp_path):
    raw, interim = tmp_path / "raw", tmp_path / "interim"
    result = runner.invoke(app, ["compose", "--a", str(real_dir / "dataset-1_kick_normal_001.bvh"),
                                 "--b", str(real_dir / "dataset-1_punch_normal_001.bvh"),
                                 "--out", str(raw / "good")])
    assert result.exit_code == 0
    (raw / "bad").mkdir()
    (raw / "bad" / "take.yaml").write_text("fighters: {A: {file: A.bvh}, B: {file: A.bvh}}\n")
    (raw / "bad" / "A.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n")
    result = runner.invoke(app, ["ingest", "--raw", str(raw), "--out", str(interim)])
    assert result.exit_code == 0, result.output
    assert "1 failed" in result.output and "skipped bad" in result.output
    assert runner.invoke(app, ["features", "--interim", str(interim)]).exit_code == 0
    assert (interim / "features" / "good.parquet").exists()
    assert not (interim / "features" / "bad.parquet").exists()
    summary = runner.invoke(app, ["summary", "--raw", str(raw), "--interim", str(interim)])
    assert summary.exit_code == 0 and "failed bad" in summary.output


def test_empty_selection_is_a_clear_message(tmp_path):
    (tmp_path / "raw").mkdir()
    result = runner.invoke(app, ["ingest", "--raw", str(tmp_path / "raw"), "--out",
                                 str(tmp_path / "i")])
    assert result.exit_code == 1
    assert "no take folders found" in result.output and "Traceback" not in result.output
