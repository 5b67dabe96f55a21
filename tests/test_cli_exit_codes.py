"""Exit codes and messages of the command line (docs/cli.md): every user mistake is a
one-line message with exit code 3, no traceback; --version, --help, Ctrl-C."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from passenger_ocp.cli import EXIT_CODES, main
from passenger_ocp.ocp.cli import design_seat_main, plan_speed_main

REPO = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent


def run_module(args, *, cwd, timeout=120, env_extra=None, **kw):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(TESTS)]),
           "MPLBACKEND": "Agg", **(env_extra or {})}
    return subprocess.run([sys.executable, "-m", "passenger_ocp", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout, **kw)


def test_exit_code_table_is_the_documented_one():
    assert sorted(EXIT_CODES) == [0, 1, 2, 3, 130]
    doc = (REPO / "docs" / "cli.md").read_text()
    for code in EXIT_CODES:
        assert f"| {code} " in doc


def test_version_help_and_python_dash_m(tmp_path):
    from passenger_ocp import __version__

    proc = run_module(["--version"], cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout.strip() == f"passenger-ocp {__version__}"
    proc = run_module(["--help"], cwd=tmp_path)
    assert proc.returncode == 0 and "design-seat" in proc.stdout and "Exit codes" in proc.stdout


def test_help_shows_defaults_and_the_right_program_name(capsys):
    assert main(["run", "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: passenger-ocp run ")
    out = " ".join(out.split())
    assert "(default: 0.02)" in out and "(default: 50 / 20)" in out
    assert main(["equilibrium", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "--output DIR" in out and "(default: out)" in out and "--out " not in out
    assert main(["study", "--help"]) == 0
    assert "--allow-evaluator" in capsys.readouterr().out


@pytest.mark.parametrize("argv, fragment", [
    (["design-seat", "--intervals", "abc"], "invalid int value: 'abc'"),
    (["design-seat", "--no-such-flag"], "unrecognized arguments: --no-such-flag"),
    (["plan-speed", "--humps", "25:x"], "--humps"),
    (["equilibrium", "--t-end", "-1"], "--t-end must be a positive number, got -1.0"),
    (["no-such-command"], "unknown command 'no-such-command'"),
    (["study"], "the following arguments are required: toml"),
])
def test_usage_errors_exit_3_with_one_line(argv, fragment, capsys):
    assert main(argv) == 3
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err


@pytest.mark.parametrize("toml, fragment", [
    ("[solver]\nintervals = 0\n", "intervals must be >= 1, got 0"),
    ("[solver]\nintervals = -5\n", "intervals must be >= 1, got -5"),
    ("[solver]\nintervals = \"abc\"\n", "intervals must be an integer, got 'abc'"),
    ("[solver]\ndegree = 0\n", "degree must be >= 1, got 0"),
    ("[solver]\ndegree = 99\n", "degree must be <= 9"),
    ("[solver]\ntol = -1\n", "tol must be > 0, got -1.0"),
    ("[solver]\ntranscription = \"pseudo\"\n", "'pseudo'"),
    ("[solver]\nhessian_approximation = \"bfgs\"\n", "'bfgs'"),
    ("[design]\ntravel_limit = \"20mm\"\n", "travel_limit must be a finite number, got '20mm'"),
    ("[design]\nkeep_contact = 1\n", "keep_contact must be true or false, got 1"),
    ("[output]\ndirectry = \"x\"\n", "unknown key(s) ['directry'] in [output]"),
    ("[[scenario]]\nkind = \"hump\"\nspeed = true\n", "speed must be a finite number, got True"),
    ("[[scenario]]\nkind = \"teleport\"\n", "unknown kind 'teleport'"),
    ("[design\n", "not valid TOML"),
    ("a = " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
])
def test_bad_design_configs_exit_3_before_any_solve(tmp_path, toml, fragment, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml)
    out = tmp_path / "out"
    assert design_seat_main(["--config", str(cfg), "--output", str(out), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert fragment in err, err
    assert "Traceback" not in err and err.count("\n") <= 2
    assert not (out / "summary.json").exists()


def test_binary_config_and_unusable_files_exit_3(tmp_path, capsys):
    binary = tmp_path / "b.toml"
    binary.write_bytes(b"\xff\xfe\x00garbage\x80" * 50)
    assert design_seat_main(["--config", str(binary), "--quiet"]) == 3
    assert "not UTF-8" in capsys.readouterr().err
    assert design_seat_main(["--config", str(tmp_path), "--quiet"]) == 3
    assert "not a regular file" in capsys.readouterr().err
    assert design_seat_main(["--config", "/dev/zero", "--quiet"]) == 3   # no hang
    assert "not a regular file" in capsys.readouterr().err
    assert design_seat_main(["--config", str(tmp_path / "missing.toml")]) == 3
    assert "not found" in capsys.readouterr().err


@pytest.mark.parametrize("make_output", [
    lambda tmp: tmp / "afile",                      # a file
    lambda tmp: tmp / "afile" / "below",            # a path under a file
    lambda tmp: Path("/proc/passenger_ocp_out"),    # a place nobody can write
])
def test_output_path_problems_exit_3_before_solving(tmp_path, make_output, capsys):
    (tmp_path / "afile").write_text("x")
    out = make_output(tmp_path)
    assert design_seat_main(["--output", str(out), "--quiet", "--intervals", "4"]) == 3
    err = capsys.readouterr().err
    assert "cannot be written" in err and str(out) in err and "Traceback" not in err


def test_csv_scenario_errors_never_echo_the_file(tmp_path, capsys):
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:root:/root:/bin/bash\nline two\n")
    cfg = tmp_path / "c.toml"
    cfg.write_text('[[scenario]]\nkind = "csv"\nfile = "secret.txt"\n')
    assert design_seat_main(["--config", str(cfg), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "root" not in err.replace(str(tmp_path), "") and "line two" not in err
    assert "header" in err
    # relative paths are relative to the config, not to the current directory
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "c.toml").write_text(cfg.read_text())
    assert design_seat_main(["--config", str(tmp_path / "sub" / "c.toml"), "--quiet"]) == 3
    assert str(tmp_path / "sub" / "secret.txt") in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("t,heave_vel\n0,0\n0.1,secret_value\n")
    cfg.write_text('[[scenario]]\nkind = "csv"\nfile = "bad.csv"\n')
    assert design_seat_main(["--config", str(cfg), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "line 3, column 2: not a number" in err and "secret_value" not in err


def test_obstacle_past_the_end_of_the_road_exit_3(tmp_path, capsys):
    assert plan_speed_main(["--length", "60", "--humps", "58:0.06", "--quiet",
                            "--output", str(tmp_path)]) == 3
    assert "past the end of the road (length = 60 m)" in capsys.readouterr().err


def test_debug_shows_the_traceback(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[solver]\nintervals = 0\n")
    assert main(["design-seat", "--config", str(cfg), "--debug"]) == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and "intervals must be >= 1" in err


def test_ctrl_c_exits_130_without_traceback(tmp_path):
    """SIGINT during a study case (a 30 s evaluation): exit 130, 'interrupted', no
    traceback."""
    toml = tmp_path / "s.toml"
    toml.write_text('name = "sleepy"\nevaluate = "study_fixtures:logged_transmissibility"\n'
                    'metrics = ["peak"]\nparallel = false\n'
                    f'[fixed]\nlog_path = "{tmp_path / "log.jsonl"}"\ndelay = 30.0\n'
                    "[grid]\nk_seat = [4.0e4]\nb_seat = [900.0]\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(TESTS)])}
    proc = subprocess.Popen([sys.executable, "-m", "passenger_ocp", "study", str(toml),
                             "--allow-evaluator", "study_fixtures:logged_transmissibility",
                             "--no-progress"], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            # a test run started in the background of a shell inherits
                            # SIGINT ignored, and Python keeps an ignored SIGINT ignored
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while not (tmp_path / "log.jsonl").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
