"""The command line: every command runs from a subprocess and writes what it promises."""

from __future__ import annotations

import json
import subprocess
import sys

import gaitbo
import pytest


def _gaitbo(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "gaitbo.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def test_version():
    out = _gaitbo("--version")
    assert out.returncode == 0
    assert out.stdout.strip() == f"gaitbo {gaitbo.__version__}"


def test_demo_writes_fig2_and_finds_the_global_minimum(tmp_path):
    out = _gaitbo("demo", "--out", str(tmp_path / "demo"))
    assert out.returncode == 0, out.stderr
    fig = tmp_path / "demo" / "fig2_bo_1d.png"
    assert fig.stat().st_size > 20_000
    summary = json.loads((tmp_path / "demo" / "demo.json").read_text())
    assert summary["evaluations"] == 12
    # The demo function's global minimum is near -0.41 (a local one sits near 1.6).
    assert abs(summary["recommended_x"] - summary["true_argmin_on_grid"]) < 0.1


def test_bad_argument_is_a_clear_error(tmp_path):
    out = _gaitbo("demo", "--n-init", "-3", "--out", str(tmp_path))
    assert out.returncode == 2
    assert "n_init" in out.stderr


# ---------------------------------------------------------------------- exit status
# Every command runs through gaitbo.lab.run_command: the lab's documented exit statuses and one
# line on stderr for each problem, never a traceback.
def _one_error_line(err: str, command: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"gaitbo {command}: error: "), err
    return lines[0]


def test_an_out_folder_that_is_a_file_is_a_file_problem_not_a_traceback(tmp_path):
    from gaitbo import lab

    taken = tmp_path / "taken"
    taken.write_text("not a folder\n")
    out = _gaitbo("demo", "--out", str(taken))
    assert out.returncode == lab.EXIT_JOURNAL == 3
    assert str(taken) in _one_error_line(out.stderr, "demo")


def test_a_closed_output_pipe_is_exit_141_for_every_command():
    from gaitbo import lab

    with subprocess.Popen(
        [sys.executable, "-m", "gaitbo.cli", "fox-sim", "--duration", "1", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    ) as p:
        p.stdout.close()  # the reader leaves before the metrics are printed
        err = p.stderr.read()
        code = p.wait(timeout=120)
    assert code == lab.EXIT_PIPE == 141 and err == ""


def test_fox_sim_bad_input_is_one_line_on_stderr(capsys):
    from gaitbo.cli import main

    assert main(["fox-sim", "--duration", "1", "--friction", "-2"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "friction" in _one_error_line(err, "fox-sim")


@pytest.mark.parametrize(
    "raised, code, words",
    [
        (RuntimeError("boom"), 1, "internal error (RuntimeError: boom)"),
        (KeyboardInterrupt(), 130, "interrupted; everything recorded so far is kept"),
        (ValueError("--seed: bad"), 2, "--seed: bad"),
    ],
)
def test_what_a_command_raises_maps_to_the_documented_status(
    monkeypatch, capsys, tmp_path, raised, code, words
):
    from gaitbo import cli

    def demo_frames(*args, **kwargs):
        raise raised

    monkeypatch.setattr(cli, "demo_frames", demo_frames)
    assert cli.main(["demo", "--out", str(tmp_path)]) == code
    err = capsys.readouterr().err
    if code == 130:
        assert err.strip() == f"gaitbo demo: {words}"
    else:
        assert words in _one_error_line(err, "demo")


def test_every_command_module_runs_through_the_same_handler(tmp_path, capsys):
    # The stand-alone entry points of the experiments report like `gaitbo COMMAND`.
    from gaitbo.experiments import fox, lqr, rmp

    taken = tmp_path / "taken"
    taken.write_text("")
    for name, main in (("fox", fox.main), ("lqr", lqr.main), ("rmp", rmp.main)):
        assert main(["--quick", "--out", str(taken)]) == 3, name
        assert str(taken) in _one_error_line(capsys.readouterr().err, name)
