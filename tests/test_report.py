"""Design and study reports (self-contained, valid HTML with every verified metric and
every plot) and the units of the JSON and NetCDF outputs."""

import base64
import json
from html.parser import HTMLParser

import numpy as np
import pytest

_VOID = {"meta", "img", "br", "hr", "link", "input", "col", "area", "base", "wbr", "source"}


class StrictHTML(HTMLParser):
    """html.parser with an error for every unbalanced or unclosed element."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.errors, self.images, self.text = [], [], [], []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs).get("src", ""))
        if tag not in _VOID:
            self.stack.append((tag, self.getpos()))

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1][0] != tag:
            self.errors.append(f"unexpected </{tag}> at {self.getpos()}, open: "
                               f"{[t for t, _ in self.stack[-3:]]}")
        else:
            self.stack.pop()

    def handle_data(self, data):
        self.text.append(data)

    def check(self, text):
        self.feed(text)
        self.close()
        self.errors += [f"<{t}> at {p} never closed" for t, p in self.stack]
        return self


def parse(path):
    p = StrictHTML().check(path.read_text(encoding="utf-8"))
    assert not p.errors, p.errors[:5]
    return p


SEAT_TOML = """
[design]
variables = ["k_seat", "b_seat"]
travel_limit = 0.02
[[scenario]]
kind = "hump"
speed = 10.0
length = 0.5
height = 0.03
shape = "cosine"
duration = 0.8
[[scenario]]
kind = "random_heave"
rms = 0.03
band = [1.0, 20.0]
duration = 0.6
seed = 1
weight = 3.0
[solver]
intervals = 16
"""


@pytest.fixture(scope="module")
def seat_run(tmp_path_factory):
    from passenger_ocp.cli import main

    d = tmp_path_factory.mktemp("seat_report")
    (d / "seat.toml").write_text(SEAT_TOML)
    out = d / "out"
    code = main(["design-seat", "--config", str(d / "seat.toml"), "--output", str(out),
                 "--quiet", "--animate", "--plot-formats", "svg"])
    return code, out


@pytest.mark.slow
def test_design_report_is_valid_and_complete(seat_run):
    code, out = seat_run
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    p = parse(out / "report.html")
    text = " ".join(p.text)
    html = (out / "report.html").read_text()
    fmt = "{:.6g}".format
    # every verified metric of the summary: total, per scenario, index terms, constraints
    values = [summary["objective"]["initial_verified"], summary["objective"]["optimal_verified"]]
    for v in summary["per_scenario"].values():
        values += [v["initial_verified"], v["optimal_verified"]]
    for design in ("initial", "optimal"):
        for terms in summary["breakdown"][design].values():
            values += list(terms.values())
    for c in summary["constraints"]:
        values += [c["verified_min"], c["verified_max"], c["initial_min"], c["initial_max"],
                   c["margin"]]
    # the comfort metrics (ISO a_w, VDV, SEAT, lumbar) of both designs in every scenario
    n_metrics = 0
    for design in ("initial", "optimal"):
        for scen, ms in summary["metrics"][design].items():
            for m, d in ms.items():
                if m != "index" and d["value"] is not None:
                    values.append(d["value"])
                    n_metrics += 1
    assert n_metrics >= 2 * 2 * 4, summary["metrics"]
    missing = [v for v in values if fmt(v) not in text]
    assert not missing, missing[:5]
    assert "ISO 2631-1 a_w" in text and "SEAT value" in text
    for scen in summary["per_scenario"]:
        assert f"scenario {scen}" in text
        for design in ("initial", "optimal"):       # the validity verdict of every run
            assert f"{design}, scenario {scen}" in text
    for name, (lo, hi) in summary["bounds"].items():
        assert name in text and fmt(lo) in text and fmt(hi) in text
    assert "N/m" in text and "N s/m" in text and " J " in f" {text} "
    # every plot and animation of the output directory, embedded byte for byte
    files = sorted(out.glob("*.png")) + sorted(out.glob("animation_*.gif"))
    assert {f.stem for f in out.glob("*.png")} == {"parameters", "histories", "breakdown",
                                                    "scenarios"}
    assert len(list(out.glob("animation_*.gif"))) == 2
    for f in files:
        assert base64.b64encode(f.read_bytes()).decode() in html, f.name
    assert len(p.images) == len(files)
    assert all(src.startswith("data:image/") for src in p.images)      # self-contained
    assert "http://" not in html and "https://" not in html and "<script" not in html
    # the configuration to reproduce: a design file the CLI reads back
    from passenger_ocp.ocp.cli import load_config

    cfg = load_config(out / "config.toml")
    assert cfg["design"]["variables"] == ["k_seat", "b_seat"]
    assert [s["kind"] for s in cfg["scenario"]] == ["hump", "random_heave"]
    assert "design-seat --config" in text and "passenger_ocp" in text and "casadi" in text


@pytest.mark.slow
def test_summary_json_carries_units_for_every_metric(seat_run):
    _code, out = seat_run
    s = json.loads((out / "summary.json").read_text())
    u = s["units"]
    assert u["objective"] == u["per_scenario"] == u["breakdown"] == "J"
    assert u["timings"] == "s"
    assert u["parameters"] == {"k_seat": "N/m", "b_seat": "N s/m"}
    assert set(u["bounds"]) == set(s["bounds"])
    assert {c["name"] for c in s["constraints"]} == set(u["constraints"])
    assert u["constraints"]["seat_travel"] == "m"
    # the saved verified runs: units of every signal travel with them
    from ridecore import TimeResponse

    r = TimeResponse.load(sorted((out / "responses").glob("optimal_*.npz"))[0])
    assert r.unit("cushion_q") == "m" and r.unit("L4L5_axial_force") == "N"
    assert all(r.unit(n) for n in r.output_names)


@pytest.mark.slow
def test_study_netcdf_and_report_carry_units(tmp_path, capsys):
    import xarray as xr

    from passenger_ocp.studies import evaluators as ev
    from passenger_ocp.studies.cli import study_main

    toml = tmp_path / "tiny.toml"
    toml.write_text('name = "tiny_units"\n'
                    'evaluate = "passenger_ocp.studies.evaluators:seat_hump"\n'
                    f'metrics = {list(ev.METRICS)!r}\n'.replace("'", '"')
                    + 'parallel = false\n'
                    '[fixed]\nduration = 1.2\nhump_start = 0.5\nsettle_time = 0.1\n'
                    '[grid]\nk_seat = [40e3, 80e3]\n')
    out = tmp_path / "res.nc"
    assert study_main([str(toml), "--output", str(out), "--no-progress"]) == 0
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        for m in ev.METRICS:
            assert ds[m].attrs.get("units"), m
        assert ds["index"].attrs["units"] == "J"
        assert ds["awz_seat"].attrs["units"] == "m/s^2"
        assert ds["k_seat"].attrs["units"] == "N/m"
        assert ds["duration"].attrs["units"] == "s"
        assert "metrics_without_units" not in ds.attrs
        index = ds["index"].values
    report = tmp_path / "res_report.html"
    assert str(report.resolve()) in capsys.readouterr().out
    p = parse(report)
    text = " ".join(p.text)
    for m in ev.METRICS:
        assert m in text
    assert "{:.6g}".format(index.min()) in text and "{:.6g}".format(index.max()) in text
    assert 'evaluate = "passenger_ocp.studies.evaluators:seat_hump"' in text
