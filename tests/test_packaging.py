"""Packaging: the model, linear analysis and OCPs work without the 'studies' extra."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

#: Distributions of the 'studies' extra (pyproject.toml) and the modules they provide.
STUDIES_MODULES = ("dask", "distributed", "xarray", "h5netcdf", "h5py")


def _run_without_studies_extra(code):
    """Run ``code`` in a fresh interpreter in which the studies extra cannot be imported."""
    blocker = textwrap.dedent(f"""
        import sys
        class _Block:
            def find_spec(self, name, path=None, target=None):
                if name.split('.')[0] in {STUDIES_MODULES!r}:
                    raise ModuleNotFoundError(f"No module named {{name!r}} (blocked)")
                return None
        sys.meta_path.insert(0, _Block())
    """)
    return subprocess.run([sys.executable, "-c", blocker + textwrap.dedent(code)],
                          cwd=REPO, capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin",
                               "MPLBACKEND": "Agg"})


def test_model_linear_and_ocp_import_and_run_without_dask_xarray_hdf5():
    proc = _run_without_studies_extra("""
        import numpy as np
        import passenger_ocp, passenger_ocp.linear, passenger_ocp.ocp, vehicle
        from passenger_ocp import PassengerModel
        m = PassengerModel()
        eq = m.equilibrium()
        assert abs(eq.floor_load - 517.4) < 0.1, eq.floor_load
        sys_ = m.linearize(eq)
        assert sys_.nstates > 0
        import sys
        assert not any(k.split('.')[0] in ('dask', 'distributed', 'xarray') for k in sys.modules)
        print("OK")
    """)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip().endswith("OK")


def test_study_command_without_the_extra_says_what_to_install(tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text('name = "x"\nevaluate = "seat_hump"\nmetrics = ["index"]\n'
                    "[grid]\nk_seat = [4.0e4]\n")
    proc = _run_without_studies_extra(f"""
        import sys
        from passenger_ocp.cli import main
        sys.exit(main(["study", {str(toml)!r}, "--serial", "--no-progress"]))
    """)
    assert proc.returncode == 3, (proc.returncode, proc.stderr[-2000:])
    assert "passenger-ocp[studies]" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_project_metadata_and_the_studies_extra():
    # no invented addresses: the project has no public host yet, so no Project-URLs
    import tomllib

    meta = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert "urls" not in meta
    assert meta["readme"] == "README.md" and meta["license"] == "BSD-3-Clause"
    assert meta["license-files"] == ["LICENSE"] and (REPO / "LICENSE").is_file()
    assert not any(c.startswith("License ::") for c in meta["classifiers"])
    deps = " ".join(meta["dependencies"])
    for name in ("dask", "distributed", "xarray", "h5netcdf", "h5py"):
        assert name not in deps
        assert any(d.startswith(name) for d in meta["optional-dependencies"]["studies"])
