"""Design-space sweeps (handling.sweep): the specification, local and Dask runs, restart, storage, CLI."""

import csv
import dataclasses
import json
import math
import os
import sys
from importlib import resources

import numpy as np
import pyarrow.dataset
import pyarrow.parquet as pq
import pytest
from distributed import Client, LocalCluster

from handling import load_vehicle, sweep
from handling.model import compiled
from handling.sweep import chunks as sweep_chunks
from handling.sweep import variations as sweep_variations
from handling.cli import main
from handling.errors import HandlingError, SpecificationError
from handling.stability import analyse
from handling.trim import trim

#: 4 variants x 12 points, 3 chunks per variant; radius 15 m at 12 m/s has no steady state.
SPEC = {
    "vehicle": "8rwtv",
    "outputs": ["steering_input", "torque_left", "torque_right", "track_speed_right", "residual"],
    "chunk_size": 5,
    "vary": {"cg_height": [0.9, 1.3], "ground.friction": {"start": 0.6, "stop": 0.8, "step": 0.2}},
    "points": {"radius": [15.0, 50.0, 100.0, 1000.0], "speed": "3:12:4.5"},
}


@pytest.fixture(scope="module", autouse=True)
def shared_cache(tmp_path_factory):
    """One compiled-graph cache for this module (and its Dask workers, which inherit the
    environment): every graph is compiled once, into a folder the workers see."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("HANDLING_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        patch.setattr(compiled, "_LOADED", {})
        yield


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The local run of SPEC, uninterrupted."""
    out = tmp_path_factory.mktemp("reference")
    result = sweep.run_sweep(SPEC, out, progress=False, log=lambda text: None)
    return result, sweep.read_results(out)


def assert_same_rows(table, expected, tolerance=0.0):
    """Same columns, same row order, equal values (NaN where NaN; floats to ``tolerance``)."""
    assert table.column_names == expected.column_names and table.num_rows == expected.num_rows
    for name in table.column_names:
        a, b = table.column(name).to_pylist(), expected.column(name).to_pylist()
        if isinstance(b[0], float):
            a, b = np.array(a), np.array(b)
            assert np.array_equal(np.isnan(a), np.isnan(b)), name
            good = ~np.isnan(b)
            assert np.all(np.abs(a[good] - b[good]) <= tolerance * np.maximum(1.0, np.abs(b[good]))), name
        else:
            assert a == b, name


def write_spec(path, text):
    path.write_text(text, encoding="utf-8")
    return path


SPEC_TOML = """
vehicle = "8rwtv"
outputs = ["steering_input", "torque_left", "torque_right", "track_speed_right", "residual"]
chunk_size = 5
[vary]
cg_height = [0.9, 1.3]
"ground.friction" = {start = 0.6, stop = 0.8, step = 0.2}
[points]
radius = [15.0, 50.0, 100.0, 1000.0]
speed = "3:12:4.5"
"""


# ----------------------------------------------------------------------------- the specification
def test_spec_builds_the_cross_product_of_variants_and_points():
    spec = sweep.parse_spec(dict(SPEC, vary={"cg_height": [0.9, 1.3], "friction": "0.6:0.8:0.2",
                                             "shape[1]": [10.7, 12.0], "environment.grade": [0.0, 0.1]}))
    assert [v.dotted for v in spec.variations] == ["hull.cg_height", "ground.friction", "ground.shape[1]",
                                                   "environment.grade"]
    assert len(spec.variants) == 16 and spec.points_per_variant == 12 and spec.total_points == 192
    # first key outer, last key inner
    assert spec.variant_values(0) == {"cg_height": 0.9, "friction": 0.6, "shape[1]": 10.7, "environment.grade": 0.0}
    assert spec.variant_values(15) == {"cg_height": 1.3, "friction": 0.8, "shape[1]": 12.0, "environment.grade": 0.1}
    assert spec.variant_values(6) == {"cg_height": 0.9, "friction": 0.8, "shape[1]": 12.0, "environment.grade": 0.0}
    v6 = spec.variants[6]
    assert v6.hull.cg_height == 0.9 and v6.ground.friction == 0.8 and v6.environment.grade == 0.0
    assert v6.ground.shape == (12.0, 10.7, 10.7, 10.7)  # only axle 1's shape exponent changed
    assert v6.hull.track_width == spec.vehicle.hull.track_width  # the rest is the base vehicle's
    assert spec.point_axes == ((15.0, 50.0, 100.0, 1000.0), (3.0, 7.5, 12.0))
    chunks = spec.chunks()
    assert len(chunks) == 16 * 3 and [c.size for c in chunks[:3]] == [5, 5, 2]
    assert chunks[4].variant == 1 and (chunks[4].start, chunks[4].stop) == (5, 10)
    names = [name for name, _ in spec.columns()]
    assert names[:8] == ["variant", "point", "cg_height", "friction", "shape[1]", "environment.grade", "radius",
                         "speed"]
    assert names[-1] == "message" and "success" in names and "residual" in names
    # radius and speed are point columns, not repeated as outputs
    assert "radius" not in spec.outputs and "speed" not in spec.outputs


def test_axle_count_keeps_the_span_and_gives_the_shipped_vehicle():
    """8RWTV with five axles is the 10RWTV (the files differ only in the count)."""
    spec = sweep.parse_spec(dict(SPEC, vary={"count": [4, 5]}))
    eight, ten = load_vehicle("8rwtv"), load_vehicle("10rwtv")
    assert spec.variants[0] == eight
    assert spec.variants[1] == dataclasses.replace(ten, name=eight.name)
    assert spec.variants[1].axles.span == eight.axles.span


@pytest.mark.parametrize("order", ["axle first", "whole key first"])
def test_one_axle_and_the_whole_key_combine_in_either_order(order):
    """``shape`` sets every axle, ``shape[1]`` then axle 1, whichever is listed first."""
    vary = {"shape[1]": [8.0, 9.0], "shape": [10.0, 11.0]}
    spec = sweep.parse_spec(dict(SPEC, vary=vary if order == "axle first" else dict(reversed(vary.items()))))
    shapes = {(spec.variant_values(i)["shape[1]"], spec.variant_values(i)["shape"]): v.ground.shape
              for i, v in enumerate(spec.variants)}
    assert shapes == {(a, w): (a, w, w, w) for a in (8.0, 9.0) for w in (10.0, 11.0)}


def test_sizes_are_refused_before_any_vehicle_is_built(monkeypatch, tmp_path, capsys):
    """80 001 variants, or a million axles: refused from the lists alone (nothing built), also by
    --dry-run; a vehicle (file) with more axles than MAX_AXLES is refused by the vehicle loader."""
    from handling.errors import VehicleError
    from handling.vehicle import vehicle_from_dict
    from handling.vehicle.parameters import MAX_AXLES

    built = []
    monkeypatch.setattr(sweep_variations, "vehicle_from_dict", lambda *args: built.append(args))
    with pytest.raises(SpecificationError, match="80,001 variants"):
        sweep.parse_spec(with_(vary={"cg_height": "0.5:80.5:0.001"}))
    with pytest.raises(SpecificationError, match="key 'vary.axles.count': 1000000 axles is more than"):
        sweep.parse_spec(with_(vary={"axles.count": [1000000]}))
    assert built == []
    monkeypatch.undo()
    path = write_spec(tmp_path / "spec.toml", SPEC_TOML.replace("cg_height = [0.9, 1.3]", '"axles.count" = [1000000]'))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--dry-run"]) == 2
    assert "1000000 axles is more than a vehicle may have" in capsys.readouterr().err
    data = load_vehicle("8rwtv").to_dict()
    span = data["axles"]["positions"][0] - data["axles"]["positions"][-1]
    data["ground"] = {k: v[0] if isinstance(v, list) else v for k, v in data["ground"].items()}
    data["axles"]["suspension_stiffness"] = data["axles"]["suspension_stiffness"][0]
    del data["suspension"]  # a tonne of road wheels at each of 100 stations would outweigh the vehicle
    assert data["axles"]["relaxation_length"] == "contact"  # one word for any count of road wheels
    at_most = dict(data, axles={**data["axles"], "positions": list(np.linspace(span / 2, -span / 2, MAX_AXLES))})
    assert vehicle_from_dict(at_most, "x").axle_count == MAX_AXLES
    for axles in ({**data["axles"], "positions": list(np.linspace(span / 2, -span / 2, MAX_AXLES + 1))},
                  {**{k: v for k, v in data["axles"].items() if k != "positions"}, "count": 10**6, "span": span}):
        with pytest.raises(VehicleError, match=f"at most {MAX_AXLES}"):
            vehicle_from_dict(dict(data, axles=axles), "x")


def test_spec_hash_changes_with_anything_that_changes_the_results():
    base = sweep.parse_spec(SPEC).hash
    assert sweep.parse_spec(dict(SPEC)).hash == base
    assert sweep.parse_spec(dict(SPEC, chunk_size=6)).hash != base
    assert sweep.parse_spec(dict(SPEC, points={"radius": [15.0], "speed": [3.0]})).hash != base
    assert sweep.parse_spec(dict(SPEC, vary={"cg_height": [0.9, 1.31]})).hash != base
    assert sweep.parse_spec(dict(SPEC, outputs=["steering_input"])).hash != base


def with_(**changes):
    data = json.loads(json.dumps(SPEC))
    for key, value in changes.items():
        if value is None:
            data.pop(key)
        else:
            data[key] = value
    return data


MALFORMED = [
    (with_(output=["speed"]), "key 'output': unknown key (did you mean 'outputs'?)"),
    (with_(vehicle=None), "key 'vehicle': missing"),
    (with_(vehicle="9rwtv"), "key 'vehicle'"),
    (with_(vary={"cg_hieght": [1.0]}), "key 'vary.cg_hieght': unknown vehicle parameter (did you mean 'cg_height'?)"),
    (with_(vary={"hull.friction": [1.0]}), "key 'vary.hull.friction': unknown vehicle parameter"),
    (with_(vary={"positions": [1.0]}), "key 'vary.positions': unknown vehicle parameter"),
    (with_(vary={"cg_height": {"start": 1.0, "stop": 0.5, "step": 0.1}}), "key 'vary.cg_height': bad range"),
    (with_(vary={"cg_height": {"start": 1.0, "stop": 1.5, "step": 0}}), "key 'vary.cg_height': bad range"),
    (with_(vary={"cg_height": {"start": 1.0, "stop": 1.5}}), "key 'vary.cg_height.step': missing"),
    (with_(vary={"cg_height": {"start": 1.0, "stop": 1.5, "step": 0.1, "by": 2}}), "key 'vary.cg_height.by'"),
    (with_(vary={"cg_height": "1:2"}), "key 'vary.cg_height': bad range '1:2'"),
    (with_(vary={"cg_height": "1:x:0.1"}), "key 'vary.cg_height': bad range '1:x:0.1'"),
    (with_(vary={"cg_height": ["1.0"]}), "key 'vary.cg_height': values must be numbers, got str"),
    (with_(vary={"cg_height": [True]}), "key 'vary.cg_height': values must be numbers, got bool"),
    (with_(vary={"cg_height": []}), "key 'vary.cg_height': has no values"),
    (with_(vary={"cg_height": [1.0, 1.0]}), "key 'vary.cg_height': the value 1.0 is listed twice"),
    (with_(vary={"shape": [[10.7, 12.0]]}), "key 'vary.shape': give a flat list"),
    (with_(vary={"cg_height": [1.0], "hull.cg_height": [2.0]}), "key 'vary.hull.cg_height': varies the same"),
    (with_(vary={"cg_height": [-0.5]}), "key 'vary.cg_height': cg_height = -0.5 makes an invalid vehicle: "
                                        "key 'hull.cg_height': must be >= 0"),
    (with_(vary={"ackermann": [0.5]}), "key 'vary.ackermann': ackermann = 0.5 makes an invalid vehicle: "
                                       "key 'axles.ackermann'"),
    (with_(vary={"count": [4.5]}), "key 'vary.count': values must be integers"),
    (with_(vary={"count": [1]}), "key 'vary.count'"),
    (with_(vary={"count": [4, 5], "shape[1]": [12.0]}), "key 'vary.count': cannot change the axle count of "
                                                        "8RWTV: its ground.shape differs per axle"),
    (with_(vary={"shape[9]": [12.0]}), "key 'vary.shape[9]': 8RWTV has 4 axles"),
    (with_(vary={"cg_height[1]": [1.0]}), "key 'vary.cg_height[1]': 'hull.cg_height' is not a per-axle key"),
    (with_(vary=[1, 2]), "key 'vary': must be a table"),
    (with_(points=None), "key 'points': missing"),
    (with_(points={"radius": [100.0]}), "key 'points': needs exactly two quantities"),
    (with_(points={"radius": [100.0], "speed": [3.0], "yaw_rate": [0.1]}), "key 'points': needs exactly two"),
    (with_(points={"radius": [100.0], "velocity": [3.0]}), "key 'points.velocity': unknown quantity"),
    (with_(points={"radius": [0.0, 100.0], "speed": [3.0]}), "key 'points.radius': radius 0 is a point turn"),
    (with_(points={"radius": [100.0], "speed": [-3.0]}), "key 'points.speed': speed must be > 0"),
    # the checks of handling trim, on every point (a vanishing radius has no finite curvature)
    (with_(points={"radius": [100.0, 1e-320], "speed": [3.0]}), "key 'points.radius': radius 9.99989e-321 is too "
                                                                 "small"),
    (with_(points={"radius": [100.0, math.inf], "yaw_rate": [0.0, 0.1]}), "key 'points': straight driving"),
    (with_(vary={"count": [4, 1000000]}), "key 'vary.count': 1000000 axles is more than a vehicle may have (at "
                                          "most 100"),
    (with_(points={"radius": [100.0], "curvature": [0.01]}), "radius and curvature are the same quantity"),
    (with_(points={"radius": 100.0, "speed": {"start": 1}}), "key 'points.speed.stop': missing"),
    (with_(outputs=["steering_input", "sprocket_torque"]), "key 'outputs': unknown output 'sprocket_torque'"),
    (with_(outputs="steering_input"), "key 'outputs': must be a non-empty list"),
    (with_(outputs=["Fz_5L"]), "key 'outputs': unknown output 'Fz_5L'"),
    (with_(chunk_size=0), "key 'chunk_size': must be an integer in 1..100000"),
    (with_(chunk_size=2.5), "key 'chunk_size': must be an integer in 1..100000"),
]


@pytest.mark.parametrize("data, expected", MALFORMED, ids=[m[1][:40] for m in MALFORMED])
def test_malformed_specification_names_the_key(data, expected):
    with pytest.raises(SpecificationError) as caught:
        sweep.parse_spec(data, source="study.toml")
    assert str(caught.value).startswith("sweep specification 'study.toml': ")
    assert expected in str(caught.value)


def test_ambiguous_bare_key_asks_for_the_section(monkeypatch):
    monkeypatch.setitem(sweep_variations.PARAMETERS, "friction", ("ground", "environment"))
    with pytest.raises(SpecificationError, match=r"key 'vary.friction': is ambiguous: write ground.friction or "
                                                 r"environment.friction"):
        sweep.parse_spec(with_(vary={"friction": [0.5]}))
    assert sweep.parse_spec(with_(vary={"ground.friction": [0.5]})).variants[0].ground.friction == 0.5


def test_spec_file_errors_and_relative_vehicle_path(tmp_path):
    with pytest.raises(SpecificationError, match="is not valid TOML"):
        sweep.load_spec(write_spec(tmp_path / "bad.toml", "vehicle = \n"))
    folder = tmp_path / "study"
    folder.mkdir()
    shipped = resources.files("handling.vehicle").joinpath("shipped/8rwtv.toml").read_text(encoding="utf-8")
    (folder / "mine.toml").write_text(shipped.replace('"8RWTV"', '"MINE"'), encoding="utf-8")
    spec = sweep.load_spec(write_spec(folder / "spec.toml", SPEC_TOML.replace('"8rwtv"', '"mine.toml"')))
    assert spec.vehicle.name == "MINE" and len(spec.variants) == 4


# ----------------------------------------------------------------------------- local runs
def test_local_rows_are_the_trims_of_each_variant(reference):
    result, table = reference
    assert result.success and result.computed == 12 and result.reused == 0 and not result.failed
    assert result.storage == "parquet" and len(result.files) == 12 and table.num_rows == 48
    assert result.points_computed == 48 and result.points_per_second > 0
    rows = table.to_pylist()
    assert [r["variant"] for r in rows] == [v for v in range(4) for _ in range(12)]
    assert [r["point"] for r in rows[:12]] == list(range(12))
    spec = sweep.parse_spec(SPEC)
    failures = 0
    for row in rows:
        assert (row["cg_height"], row["ground.friction"]) == tuple(spec.variant_values(row["variant"]).values())
        assert (row["radius"], row["speed"]) == (spec.point_axes[0][row["point"] // 3],
                                                 spec.point_axes[1][row["point"] % 3])
        single = trim(spec.variants[row["variant"]], radius=row["radius"], speed=row["speed"])
        assert row["success"] == single.success
        if single.success:
            assert row["message"] == "" and row["residual"] < 1e-9
            assert row["steering_input"] == pytest.approx(single.steering_input, rel=1e-9, abs=1e-12)
            assert row["torque_left"] == pytest.approx(single.outputs["torque_left"], rel=1e-9, abs=1e-9)
            assert row["track_speed_right"] == pytest.approx(single.inputs["track_speed_right"], rel=1e-9)
        else:
            failures += 1
            assert "no steady state" in row["message"] and math.isnan(row["steering_input"])
    assert failures == result.point_failures >= 4  # 15 m at 12 m/s is beyond the friction limit
    # every variant is its own vehicle: at 100 m and 7.5 m/s the four need four different inputs
    at_point = [r["steering_input"] for r in rows if (r["radius"], r["speed"]) == (100.0, 7.5)]
    assert len(at_point) == 4 and len(set(at_point)) == 4
    manifest = json.loads((result.out / "_manifest.json").read_text())
    assert manifest["spec_hash"] == spec.hash and manifest["state"] == "finished"
    assert [c["status"] for c in manifest["chunks"]] == ["done"] * 12
    assert sum(c["failures"] for c in manifest["chunks"]) == failures
    metadata = pq.read_schema(result.files[0]).metadata
    assert metadata[b"handling_sweep_hash"].decode() == spec.hash


def test_dask_local_cluster_gives_the_same_rows(reference, tmp_path):
    _, local = reference
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        result = sweep.run_sweep(SPEC, tmp_path / "dask", client=client, progress=False)
        assert client.status == "running"  # the caller's client stays open
    assert result.success and result.computed == 12 and result.mode.startswith("dask tcp://")
    assert_same_rows(sweep.read_results(tmp_path / "dask"), local, tolerance=1e-12)
    workers = {c["worker"] for c in json.loads((tmp_path / "dask" / "_manifest.json").read_text())["chunks"]}
    assert workers and all(not w.endswith(f":{os.getpid()}") for w in workers)  # solved in worker processes


def test_restart_after_an_interruption_recomputes_nothing_that_was_done(reference, tmp_path, monkeypatch):
    _, complete = reference
    solved = []

    def interrupt_at_the_fourth(index):
        if len(solved) == 3:
            raise KeyboardInterrupt
        solved.append(index)

    monkeypatch.setattr(sweep_chunks, "CHUNK_HOOK", interrupt_at_the_fourth)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(SPEC, tmp_path, progress=False)
    files = sorted(tmp_path.glob("chunk-*.parquet"))
    assert solved == [0, 1, 2] and len(files) == 3
    assert not list(tmp_path.glob(".*tmp"))  # no half-written file
    manifest = json.loads((tmp_path / "_manifest.json").read_text())
    assert manifest["state"] == "interrupted"
    assert [c["status"] for c in manifest["chunks"]].count("done") == 3
    stamps = {f.name: f.stat().st_mtime_ns for f in files}

    solved.clear()
    monkeypatch.setattr(sweep_chunks, "CHUNK_HOOK", solved.append)
    result = sweep.run_sweep(SPEC, tmp_path, progress=False)
    assert solved == list(range(3, 12))
    assert result.success and result.computed == 9 and result.reused == 3 and result.points_computed == 48 - 12
    assert {f.name: f.stat().st_mtime_ns for f in files} == stamps
    assert_same_rows(sweep.read_results(tmp_path), complete)
    assert result.point_failures == sum(not s for s in complete.column("success").to_pylist())

    solved.clear()
    again = sweep.run_sweep(SPEC, tmp_path, progress=False)
    assert solved == [] and again.computed == 0 and again.reused == 12 and again.points_computed == 0


def test_a_failing_chunk_is_reported_and_the_rest_kept(tmp_path, monkeypatch, capsys):
    def fail_chunk_five(index):
        if index == 5:
            raise RuntimeError("deliberate failure")

    monkeypatch.setattr(sweep_chunks, "CHUNK_HOOK", fail_chunk_five)
    path = write_spec(tmp_path / "spec.toml", SPEC_TOML)
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--no-progress"])
    assert code == 1
    err = capsys.readouterr().err
    assert "chunk 5 (variant 1: cg_height = 0.9, ground.friction = 0.8; points 10..11) failed: RuntimeError: " \
           "deliberate failure" in err
    assert "1 of 12 chunks failed" in err
    names = sorted(f.name.split("-")[1] for f in (tmp_path / "out").glob("chunk-*.parquet"))
    assert names == [f"{i:06d}" for i in range(12) if i != 5]
    manifest = json.loads((tmp_path / "out" / "_manifest.json").read_text())
    assert manifest["chunks"][5]["status"] == "failed"
    assert manifest["chunks"][5]["error"] == "RuntimeError: deliberate failure"

    solved = []
    monkeypatch.setattr(sweep_chunks, "CHUNK_HOOK", solved.append)
    result = sweep.run_sweep(path, tmp_path / "out", progress=False)
    assert solved == [5] and result.success and result.reused == 11


def test_a_chunk_failing_on_a_dask_worker_is_reported_via_the_scheduler_option(reference, tmp_path, monkeypatch,
                                                                              capsys):
    """In-process workers see the test hook; the CLI connects by address and closes its client."""
    def fail_chunk_five(index):
        if index == 5:
            raise RuntimeError("deliberate failure")

    monkeypatch.setattr(sweep_chunks, "CHUNK_HOOK", fail_chunk_five)
    path = write_spec(tmp_path / "spec.toml", SPEC_TOML)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster:
        code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler", cluster.scheduler_address,
                     "--no-progress"])
        assert len(cluster.scheduler.clients) <= 1  # the command's client is closed again
    captured = capsys.readouterr()
    assert code == 1 and f"(dask {cluster.scheduler_address})" in captured.out
    assert "chunk 5 (variant 1" in captured.err and "failed: RuntimeError: deliberate failure" in captured.err
    table = sweep.read_results(tmp_path / "out")
    assert sorted(set(table.column("variant").to_pylist())) == [0, 1, 2, 3] and table.num_rows == 48 - 2
    kept = reference[1].filter(np.array([not (r["variant"] == 1 and r["point"] >= 10)
                                         for r in reference[1].select(["variant", "point"]).to_pylist()]))
    assert_same_rows(table, kept, tolerance=1e-12)


def test_ranges_give_the_values_as_written():
    spec = sweep.parse_spec(with_(vary={"friction": "0.1:0.5:0.1", "track_width": {"start": 2.4, "stop": 3.0,
                                                                                    "step": 0.2}}))
    assert spec.variations[0].values == (0.1, 0.2, 0.3, 0.4, 0.5)
    assert spec.variations[1].values == (2.4, 2.6, 2.8, 3.0)


# ----------------------------------------------------------------------------- outputs and storage
def test_stability_outputs_and_a_varied_axle_count(tmp_path):
    spec = dict(SPEC, vary={"count": [4, 5]}, points={"radius": [100.0], "speed": [3.0, 7.0]},
                outputs=["steering_input", "classification", "S", "K", "Fz_5L"])
    result = sweep.run_sweep(spec, tmp_path, progress=False)
    rows = sweep.read_results(tmp_path).to_pylist()
    assert result.success and len(rows) == 4
    assert math.isnan(rows[0]["Fz_5L"]) and rows[2]["Fz_5L"] > 0  # four axles have no fifth
    ten = trim("10rwtv", radius=100.0, speed=7.0)
    assert rows[3]["steering_input"] == pytest.approx(ten.steering_input, rel=1e-9)
    for row in rows:
        vehicle = "8rwtv" if row["count"] == 4 else "10rwtv"
        expected = analyse(vehicle, radius=row["radius"], speed=row["speed"], sensitivities=False)
        assert row["classification"] == expected.classification
        assert row["S"] == pytest.approx(expected.bayar, rel=1e-12, abs=1e-6 * abs(expected.linear.C))
        assert row["K"] == pytest.approx(expected.stability_factor, rel=1e-12, abs=1e-12)


def test_combined_csv_holds_the_parquet_rows(reference, tmp_path):
    _, complete = reference
    result = sweep.run_sweep(SPEC, tmp_path, progress=False, csv=True)
    assert result.storage == "parquet" and result.success and result.csv == tmp_path / "_results.csv"
    with (tmp_path / "_results.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    expected = complete.to_pylist()
    assert len(rows) == len(expected)
    for row, want in zip(rows, expected):
        assert row["success"] == ("true" if want["success"] else "false") and row["message"] == want["message"]
        assert row["reason"] == want["reason"]
        for name in ("cg_height", "radius", "steering_input", "torque_right"):
            got = float(row[name])
            assert got == want[name] or (math.isnan(got) and math.isnan(want[name]))  # repr round-trips


@pytest.mark.parametrize("damage", ["truncate", "empty", "swap", "garbage"])
def test_a_damaged_chunk_is_never_trusted_and_is_recomputed(reference, tmp_path, monkeypatch, caplog, damage):
    _, complete = reference
    sweep.run_sweep(SPEC, tmp_path, progress=False)
    files = sorted(tmp_path.glob("chunk-*.parquet"))
    if damage == "truncate":
        files[2].write_bytes(files[2].read_bytes()[:-200])
    elif damage == "empty":
        files[2].write_bytes(b"")
    elif damage == "swap":  # another chunk's (valid) file under this chunk's name
        files[2].write_bytes(files[5].read_bytes())
    else:
        files[2].write_bytes(b"PAR1" + b"\0" * 100 + b"PAR1")
    solved = []
    monkeypatch.setattr(sweep_chunks, "CHUNK_HOOK", solved.append)
    result = sweep.run_sweep(SPEC, tmp_path, progress=False)
    assert solved == [2] and result.damaged == 1 and result.reused == 11 and result.success
    assert "cannot be trusted" in caplog.text
    assert_same_rows(sweep.read_results(tmp_path), complete)


KILLED_RUN = """
import json, os, signal, sys
from handling import sweep
from handling.sweep import chunks, run
run.MANIFEST_SHARE = float("inf")  # the manifest after every chunk, however slow its writing is here
chunks.CHUNK_HOOK = lambda index: os.kill(os.getpid(), signal.SIGKILL) if index == 5 else None
sweep.run_sweep(json.loads(sys.argv[1]), sys.argv[2], progress=False)
"""


def rows_of_chunks(table, chunk_indices, chunk_size=5, per_variant=12):
    """The rows of some chunks of SPEC (by chunk index) from a complete table."""
    per = -(-per_variant // chunk_size)
    keep = [r for r in table.to_pylist()
            if (r["variant"] * per + r["point"] // chunk_size) in chunk_indices]
    return type(table).from_pylist(keep, schema=table.schema)


def test_a_run_killed_with_sigkill_loses_no_finished_chunk(reference, tmp_path):
    """kill -9 in the middle of chunk 5: the manifest records the five chunks finished before it
    (it is rewritten after each one), read_results gives their rows and says what is missing, and
    with the manifest gone as well it still finds them (verified by their page checksums); the next
    run computes only the other seven."""
    import subprocess

    _, complete = reference
    out = tmp_path / "killed"
    killed = subprocess.run([sys.executable, "-c", KILLED_RUN, json.dumps(SPEC), str(out)], capture_output=True,
                            text=True, timeout=300)
    assert killed.returncode == -9, killed.stderr
    manifest = json.loads((out / "_manifest.json").read_text())
    assert manifest["state"] == "running"
    assert [c["index"] for c in manifest["chunks"] if c["status"] == "done"] == [0, 1, 2, 3, 4]
    notes = []
    assert_same_rows(sweep.read_results(out, log=notes.append), rows_of_chunks(complete, range(5)))
    assert notes == [f"{out}: 7 of 12 chunks have no rows (not computed yet, failed, or left out); run the sweep "
                     "again to compute only those"]
    (out / "_manifest.json").unlink()
    notes.clear()
    assert_same_rows(sweep.read_results(out, log=notes.append), rows_of_chunks(complete, range(5)))
    assert len(notes) == 1 and "no readable _manifest.json: reading its 5 chunk files" in notes[0]
    solved = []
    sweep_chunks.CHUNK_HOOK, hook = solved.append, sweep_chunks.CHUNK_HOOK
    try:
        result = sweep.run_sweep(SPEC, out, progress=False)
    finally:
        sweep_chunks.CHUNK_HOOK = hook
    assert solved == list(range(5, 12)) and result.reused == 5 and result.success
    assert_same_rows(sweep.read_results(out), complete)


def flip_a_bit_in_the_pages(path, column):
    """Flip one bit inside the pages of ``column`` such that a read without page checksums still
    succeeds and gives different values (a silent change); returns the values so read."""
    import io

    original = path.read_bytes()
    chunk = pq.read_metadata(path).row_group(0).column(pq.read_schema(path).names.index(column))
    start = chunk.dictionary_page_offset if chunk.has_dictionary_page else chunk.data_page_offset
    expected = np.array(pq.read_table(io.BytesIO(original), columns=[column]).column(column).to_pylist(), float)
    for offset in range(start + chunk.total_compressed_size - 1, start, -1):
        for bit in range(8):
            data = bytearray(original)
            data[offset] ^= 1 << bit
            try:
                got = pq.read_table(io.BytesIO(bytes(data)), columns=[column]).column(column).to_pylist()
                got = np.array(got, float)
            except Exception:
                continue
            if got.shape == expected.shape and not np.array_equal(got, expected, equal_nan=True):
                path.write_bytes(bytes(data))
                return got
    raise AssertionError(f"no single bit of {column}'s pages changes its values silently")


@pytest.mark.parametrize("manifest", ["kept", "removed"])
def test_a_flipped_bit_in_the_data_is_found_and_the_chunk_recomputed(reference, tmp_path, monkeypatch, manifest):
    """One bit of a chunk's steering_input pages flipped (pyarrow alone reads other numbers without
    complaint): the manifest's SHA-256 finds it, and without the manifest the page checksums do;
    read_results leaves the file out and says so, the next run recomputes that chunk alone."""
    _, complete = reference
    sweep.run_sweep(SPEC, tmp_path, progress=False)
    target = sorted(tmp_path.glob("chunk-*.parquet"))[3]
    silently = flip_a_bit_in_the_pages(target, "steering_input")
    clean = rows_of_chunks(complete, [3]).column("steering_input").to_pylist()
    assert not np.array_equal(silently, np.array(clean, float), equal_nan=True)
    if manifest == "removed":
        (tmp_path / "_manifest.json").unlink()
    notes = []
    table = sweep.read_results(tmp_path, log=notes.append)
    assert_same_rows(table, rows_of_chunks(complete, [i for i in range(12) if i != 3]))
    why = "its checksum differs from the manifest's" if manifest == "kept" else "a page fails its checksum"
    assert any(note.startswith(f"left out {target.name}: {why}") for note in notes), notes
    solved = []
    monkeypatch.setattr(sweep_chunks, "CHUNK_HOOK", solved.append)
    result = sweep.run_sweep(SPEC, tmp_path, progress=False, log=lambda text: None)
    assert solved == [3] and result.damaged == 1 and result.reused == 11
    assert_same_rows(sweep.read_results(tmp_path), complete)


def test_another_specification_in_the_same_folder_is_refused(reference, tmp_path):
    sweep.run_sweep(dict(SPEC, points={"radius": [100.0], "speed": [3.0]}), tmp_path, progress=False)
    with pytest.raises(SpecificationError, match="holds the results of another sweep specification"):
        sweep.run_sweep(SPEC, tmp_path, progress=False)
    result = sweep.run_sweep(SPEC, tmp_path, progress=False, overwrite=True)
    assert result.computed == 12 and len(list(tmp_path.glob("chunk-*"))) == 12
    assert_same_rows(sweep.read_results(tmp_path), reference[1])


# ----------------------------------------------------------------------------- the command line
def test_cli_sweep_csv_summary_and_restart(reference, tmp_path, capsys):
    path = write_spec(tmp_path / "spec.toml", SPEC_TOML)
    out = tmp_path / "results"
    assert main(["sweep", str(path), "--out", str(out), "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert "4 variants (2 cg_height × 2 ground.friction) × 12 points" in text and "12 chunks" in text
    assert not out.exists()
    assert main(["sweep", str(path), "--out", str(out), "--csv", "--no-progress"]) == 0
    captured = capsys.readouterr()
    assert "12 chunks computed, 0 reused" in captured.out and "points/s" in captured.out
    assert "points without a steady state" in captured.out and captured.err == ""
    with (out / "_results.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    want = reference[1].column("steering_input").to_pylist()
    assert len(rows) == 48
    # --csv FILE as in every other command (the chunks reused), and - for standard output
    named = tmp_path / "named.csv"
    assert main(["sweep", str(path), "--out", str(out), "--csv", str(named), "--no-progress"]) == 0
    assert "combined CSV: " + str(named) in capsys.readouterr().out
    assert named.read_text() == (out / "_results.csv").read_text()
    assert main(["sweep", str(path), "--out", str(out), "--csv", "-", "--no-progress"]) == 0
    assert capsys.readouterr().out == named.read_text()
    assert all(float(r["steering_input"]) == w or math.isnan(w) for r, w in zip(rows, want))
    # the folder is one Parquet dataset: the manifest and the CSV file are not taken for data
    dataset = pyarrow.dataset.dataset(out, format="parquet").to_table().sort_by([("variant", "ascending"),
                                                                                ("point", "ascending")])
    assert_same_rows(dataset.replace_schema_metadata(None), reference[1])
    assert main(["sweep", str(path), "--out", str(out), "--no-progress"]) == 0
    assert "0 chunks computed, 12 reused from an earlier run" in capsys.readouterr().out


def test_cli_malformed_spec_is_one_line_exit_2(tmp_path, capsys):
    path = write_spec(tmp_path / "spec.toml", SPEC_TOML.replace("cg_height = ", "cg_heigth = "))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "key 'vary.cg_heigth': unknown vehicle parameter" in err
    assert "Traceback" not in err


def test_scheduler_without_dask_says_what_to_install(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)
    path = write_spec(tmp_path / "spec.toml", SPEC_TOML)
    code = main(["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:8786"])
    assert code == 2
    assert 'needs dask[distributed]: pip install "handling[distributed]"' in capsys.readouterr().err


def test_unreachable_scheduler_is_a_handling_error(tmp_path):
    with pytest.raises(HandlingError, match="cannot connect to the Dask scheduler at tcp://127.0.0.1:9") as caught:
        sweep.run_sweep(SPEC, tmp_path, scheduler="tcp://127.0.0.1:9", connect_timeout=1.0)
    assert not isinstance(caught.value, ValueError)  # the CLI's exit status 1, not 2


def test_terrains_are_a_sweep_key_and_a_ground_for_the_whole_sweep(tmp_path, capsys):
    """``terrain`` under [vary] sweeps soft terrains (each variant's ground the soil law on it), at the
    top level (or ``--terrain``) it puts the base vehicle on one; the rows are the single trims of
    those vehicles."""
    from handling.trim import Trimmer
    from handling.vehicle import with_terrain

    data = {"vehicle": "8rwtv", "outputs": ["steering_input", "sinkage_1L", "classification"],
            "vary": {"terrain": ["dry_sand", "clayey_soil"], "cg_height": [0.9, 1.3]},
            "points": {"radius": [15.0, 100.0], "speed": [3.0, 6.0]}}
    spec = sweep.parse_spec(data)
    assert [v.ground.terrain for v in spec.variants] == ["dry_sand", "dry_sand", "clayey_soil", "clayey_soil"]
    assert dict(spec.columns())["terrain"] == "str"
    sweep.run_sweep(data, tmp_path / "soft", progress=False, log=lambda text: None)
    rows = sweep.read_results(tmp_path / "soft").to_pylist()
    row = next(r for r in rows if r["terrain"] == "clayey_soil" and r["cg_height"] == 1.3 and r["radius"] == 15.0
               and r["speed"] == 6.0)
    variant = dataclasses.replace(with_terrain("8rwtv", "clayey_soil"),
                                  hull=dataclasses.replace(load_vehicle("8rwtv").hull, cg_height=1.3))
    single = Trimmer(variant).solve(radius=15.0, speed=6.0).check()
    assert row["success"] and row["steering_input"] == pytest.approx(single.steering_input, rel=1e-12)
    assert row["sinkage_1L"] == pytest.approx(single.outputs["sinkage_1L"], rel=1e-12)
    top = sweep.parse_spec({**data, "terrain": "snow", "vary": {"cg_height": [0.9]}})
    assert top.variants[0].ground.terrain == "snow"
    assert sweep.parse_spec({**data, "vary": {"cg_height": [0.9]}}, terrain="lete_sand").variants[0].ground.terrain \
        == "lete_sand"
    with pytest.raises(SpecificationError, match="terrain"):
        sweep.parse_spec({**data, "vary": {"terrain": ["no such soil"]}})
    spec_path = tmp_path / "soft.toml"
    spec_path.write_text('vehicle = "6rwtv"\noutputs = ["steering_input"]\n[points]\nradius = [50.0]\nspeed = [4.0]\n')
    assert main(["sweep", str(spec_path), "--out", str(tmp_path / "cli"), "--terrain", "sandy_loam", "--dry-run"]) == 0
    assert "6RWTV" in capsys.readouterr().out


def test_a_sweep_runs_compiled_where_a_batch_of_its_points_would(tmp_path, monkeypatch):
    """A sweep's chunks are small (a few hundred points each) but the sweep is one run: its chunk
    engines take the compile setting of a batch of all its points (TrimEngine's compile_for), so
    that a sweep row runs at the batch's compiled speed. The setting each chunk asks for is
    recorded (the trims themselves run on the virtual machine here: the decision is the test)."""
    from handling.trim.engine import COMPILE_AT

    asked = []
    real = sweep_chunks.TrimEngine

    def recording(vehicle, *, threads, compiled):
        asked.append(compiled)
        return real(vehicle, threads=threads, compiled=False)
    monkeypatch.setattr(sweep_chunks, "TrimEngine", recording)
    speeds = np.linspace(2.0, 9.0, 50).tolist()
    for radii, expected in (([50.0, 100.0], None), (list(np.geomspace(50.0, 1000.0, 20)), True)):
        asked.clear()
        spec = {"vehicle": "8rwtv", "outputs": ["steering_input"], "chunk_size": 400,
                "vary": {"cg_height": [0.9, 1.1]}, "points": {"radius": radii, "speed": speeds}}
        total = 2 * len(radii) * len(speeds)
        assert (total >= COMPILE_AT) == (expected is True)
        result = sweep.run_sweep(spec, tmp_path / str(total), progress=False, log=lambda text: None)
        assert result.success and len(asked) == math.ceil(total / 2 / 400) * 2
        assert set(asked) == {expected}, (total, asked)
