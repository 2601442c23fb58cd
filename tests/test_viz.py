"""The Rerun layer: recordings written by the API and the CLI, opened offline and checked.

Each test writes an .rrd into tmp_path, checks it with ``rerun rrd verify`` (the CLI bundled with
rerun-sdk), and reads its chunks with the SDK's ``rerun.chunk.RrdReader`` to count rows per
entity path. No viewer is started.
"""

import doctest
import importlib
import math
import re
import subprocess
import sys
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from documentation import page
from rerun.chunk import RrdReader

from taptraj.cli import main
from taptraj.config import load_slider
from taptraj.model.sliding import slide
from taptraj.viz import BLUEPRINTS, Recording, schema

ROOT = Path(__file__).resolve().parents[1]
DISK = ROOT / "problems" / "aluminium_disk.yaml"
SQUARE = ROOT / "problems" / "square_block.yaml"


class Rows:
    """Row counts of one entity path in a recording."""

    def __init__(self):
        self.static = 0
        self.temporal = 0
        self.timelines: set[str] = set()
        self.components: set[str] = set()


def read(path: Path) -> dict[str, Rows]:
    """Entity path (without the leading /) -> its rows, from the recording store of ``path``."""
    out: dict[str, Rows] = defaultdict(Rows)
    for chunk in RrdReader(path).stream():
        e = out[chunk.entity_path.lstrip("/") or "/"]
        if chunk.is_static:
            e.static += chunk.num_rows
        else:
            e.temporal += chunk.num_rows
        e.timelines |= set(chunk.timeline_names)
        e.components |= set(chunk.to_record_batch().schema.names)
    return dict(out)


def time_values(path: Path, entity: str) -> np.ndarray:
    """The ``time`` timeline values (s) of an entity's temporal rows, sorted."""
    ns = []
    for chunk in RrdReader(path).stream():
        if chunk.entity_path.lstrip("/") == entity and not chunk.is_static:
            ns.extend(chunk.to_record_batch().column(schema.TIME).cast("int64").to_pylist())
    return np.sort(ns) / 1e9


def column(path: Path, entity: str, name: str, timeline: str = schema.TIME) -> list:
    """An entity's values of one component, temporal rows in ``timeline`` order."""
    rows = []
    for chunk in RrdReader(path).stream():
        if chunk.entity_path.lstrip("/") == entity and not chunk.is_static:
            batch = chunk.to_record_batch()
            rows.extend(zip(batch.column(timeline).cast("int64").to_pylist(), batch.column(name).to_pylist()))
    return [value for _, value in sorted(rows, key=lambda r: r[0])]


def column_static(path: Path, entity: str, name: str) -> list:
    """An entity's static values of one component, in the order written (the last one is shown)."""
    return [v for chunk in RrdReader(path).stream() if chunk.entity_path.lstrip("/") == entity and chunk.is_static
            for v in chunk.to_record_batch().column(name).to_pylist()]


@dataclass
class View:
    """One view of a recording's blueprint, read back from the file."""

    kind: str = ""
    name: str = ""
    origin: str = ""
    queries: tuple[str, ...] = ("$origin/**",)


def layout(path: Path) -> tuple[str | None, list[View]]:
    """The blueprint a recording carries: its time panel's timeline and its views."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    views: dict[str, View] = defaultdict(View)
    timeline = None
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        parts = chunk.entity_path.strip("/").split("/")

        def last(column):
            return batch.column(column).to_pylist()[-1] if column in batch.schema.names else None

        if parts == ["time_panel"]:
            timeline = (last("TimePanelBlueprint:timeline") or [None])[0]
        elif parts[0] == "view" and len(parts) == 2:
            v = views[parts[1]]
            v.kind, v.name, v.origin = (last(f"ViewBlueprint:{c}")[0]
                                        for c in ("class_identifier", "display_name", "space_origin"))
        elif parts[0] == "view" and parts[2:] == ["ViewContents"]:
            views[parts[1]].queries = tuple(last("ViewContents:query"))
    return timeline, list(views.values())


#: what each kind of view draws, by the archetype of a component
DRAWS = {"3D": ("LineStrips3D", "Points3D", "Boxes3D", "Arrows3D"), "TimeSeries": ("Scalars",),
         "BarChart": ("BarChart",), "TextDocument": ("TextDocument",)}
#: entities every spatial view would show: a view with only these holds no data of the run
BACKDROP = ("world/object/outline", "world/object/com", "cspace/object/marker")


def shown(view: View, entity: str) -> bool:
    """Whether ``view``'s queries (``+``/``-`` rules, a trailing ``/**``) take ``entity``."""
    taken = False
    for rule in view.queries:
        sign, _, pattern = rule.partition(" ") if rule[0] in "+-" else ("+", "", rule)
        pattern = pattern.replace("$origin", view.origin.strip("/")).strip("/")
        hit = entity == pattern or (pattern.endswith("/**") and (entity + "/").startswith(pattern[:-2]))
        if hit:
            taken = sign == "+"
    return taken


def assert_every_view_holds_data(path: Path, timeline: str, kinds: dict[str, int]) -> None:
    """The recording opens on ``timeline`` with views of ``kinds`` (kind -> count), and each view
    takes an entity it draws that is static or on that timeline (beyond the object's outline)."""
    opens_on, views = layout(path)
    assert opens_on == timeline
    assert {k: sum(v.kind == k for v in views) for k in kinds} == kinds and len(views) == sum(kinds.values())
    visible = defaultdict(set)  # entity -> archetypes it has static or on the timeline
    for chunk in RrdReader(path).stream():
        if chunk.is_static or timeline in chunk.timeline_names:
            names = chunk.to_record_batch().schema.names
            visible[chunk.entity_path.strip("/")] |= {n.split(":")[0] for n in names if ":" in n}
    for v in views:
        held = [e for e, arch in visible.items() if e not in BACKDROP and shown(v, e) and arch & set(DRAWS[v.kind])]
        assert held, f"view {v.name!r} ({v.kind}, origin {v.origin}) opens empty on {timeline}"


def verify(path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "rerun_cli", "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "verified without error" in done.stdout + done.stderr


@pytest.fixture(scope="module")
def disk():
    return load_slider(DISK)


@pytest.fixture(scope="module")
def square():
    return load_slider(SQUARE)


# --------------------------------------------------------------------------- the API
def test_slide_recording_holds_world_and_time_series(tmp_path, disk):
    s = slide(disk, [0.5, 0.1], 8.0, (0.01, 0.02, 0.3))
    path = tmp_path / "slide.rrd"
    with Recording("slide", save=path, rate_hz=50) as rec:
        traj = rec.log_slide(s, tap=0)
    verify(path)
    rows = read(path)
    n = len(traj.t)
    assert n == math.floor(s.stop_time * 50) + 2  # every 1/50 s, and the rest instant
    for entity in (schema.OBJECT, schema.CSPACE_OBJECT, schema.SERIES_V, schema.SERIES_OMEGA):
        assert rows[entity].temporal == n, entity
        assert rows[entity].timelines >= {schema.TIME, schema.TAP}
    assert "Transform3D:quaternion" in rows[schema.OBJECT].components
    assert "Scalars:scalars" in rows[schema.SERIES_V].components
    # static geometry: once, on no timeline
    for entity in (schema.OBJECT_OUTLINE, schema.OBJECT_COM, schema.ROOT, schema.CSPACE):
        assert rows[entity].static == 1 and rows[entity].temporal == 0, entity
    assert rows[schema.tap_part(0, "path")].temporal == 1
    assert rows[schema.tap_part(0, "rest")].temporal == 1
    assert rows[schema.cspace_tap_path(0)].temporal == 1
    t = time_values(path, schema.OBJECT)
    assert t[0] == pytest.approx(0.0) and t[-1] == pytest.approx(s.stop_time, abs=1e-9)
    # the layout travels with the recording
    assert len(RrdReader(path).blueprints()) == 1


def test_consecutive_taps_lie_end_to_end_and_geometry_is_logged_once(tmp_path, square):
    first = slide(square, [0.4, 0.0], 5.0)
    second = slide(square, [0.0, 0.3], -3.0, first.final_pose)
    path = tmp_path / "taps.rrd"
    with Recording("taps", save=path, rate_hz=40) as rec:
        a = rec.log_tap(
            0,
            [-0.03, -0.005, 0.0],
            [-0.03, -0.005],
            [0.08, 0.0],
            0.6,
            slide=first,
            normal=[1.0, 0.0],
            mu_contact=0.3,
        )
        b = rec.log_tap(
            1,
            [first.final_pose[0], first.final_pose[1] - 0.03, np.pi / 2],
            [first.final_pose[0], first.final_pose[1] - 0.03],
            [0.0, 0.06],
            0.4,
            slide=second,
        )
        assert a is None and b is None
        assert rec.clock == pytest.approx(first.stop_time + second.stop_time)
    verify(path)
    rows = read(path)
    n1, n2 = (len(s.sample(rate_hz=40).t) for s in (first, second))
    assert rows[schema.OBJECT].temporal == n1 + n2
    assert rows[schema.SERIES_OMEGA].temporal == n1 + n2
    assert rows[schema.OBJECT_OUTLINE].static == 1
    for k in (0, 1):
        for part in ("device", "contact", "impulse", "path", "rest"):
            e = rows[schema.tap_part(k, part)]
            assert e.temporal == 1 and schema.TAP in e.timelines, (k, part)
    assert rows[schema.tap_part(0, "normal")].temporal == 1
    assert rows[schema.tap_part(0, "friction_cone")].temporal == 1
    assert schema.tap_part(1, "normal") not in rows
    # hover values on the device and impulse
    assert any("striker_speed" in c for c in rows[schema.tap_part(0, "device")].components)
    assert any("impulse" in c for c in rows[schema.tap_part(1, "impulse")].components)
    # the second slide starts where the first came to rest
    t = time_values(path, schema.OBJECT)
    assert t[-1] == pytest.approx(first.stop_time + second.stop_time, abs=1e-9)
    assert time_values(path, schema.tap_part(1, "device"))[0] == pytest.approx(first.stop_time, abs=1e-9)


def test_cones_sets_goal_and_results(tmp_path, disk):
    path = tmp_path / "cspace.rrd"
    with Recording("cone", save=path) as rec:
        rec.log_cone("start", apex=[0.0, 0.0], slopes=[-9.0, 9.0], extent=0.03)
        rec.log_cone("goal-back", apex=[0.01, 0.17], slopes=[9.0, -9.0], extent=-0.03)
        rec.log_cspace_set("two-tap", [[0.0, 0.0], [0.01, 0.1], [0.01, 0.17], [0.0, 0.05]])
        rec.log_object(disk.body)
        rec.log_goal([0.01, 0.0, 0.17])
        rec.log_results({"speed": 0.3, "omega0": 2.0}, text="**done**")
    verify(path)
    rows = read(path)
    for entity in (
        schema.cone("start"),
        schema.cone("goal-back"),
        schema.cspace_set("two-tap"),
        schema.GOAL,
        schema.CSPACE_GOAL,
        schema.result("speed"),
        schema.result("omega0"),
    ):
        assert rows[entity].temporal == 1, entity
    # the run's summary is static: shown whatever the time cursor
    assert rows[schema.RESULTS_SUMMARY].static == 1 and rows[schema.RESULTS_SUMMARY].temporal == 0
    assert "LineStrips3D:strips" in rows[schema.cone("start")].components
    # the cone's ring: apex, the two ray ends at x = apex + extent, back to the apex
    ring = np.array(column(path, schema.cone("goal-back"), "LineStrips3D:strips")[0][0])
    assert ring[:, :2] == pytest.approx(
        np.array([[0.01, 0.17], [-0.02, 0.17 + 0.27], [-0.02, 0.17 - 0.27], [0.01, 0.17]])
    )


def test_everything_logged_is_in_the_schema_and_the_schema_is_documented(tmp_path, square):
    path = tmp_path / "all.rrd"
    s = slide(square, [0.3, 0.1], 4.0)
    with Recording("all", save=path) as rec:
        rec.log_tap(
            0, [-0.03, 0.0, 0.0], [-0.03, 0.0], [0.05, 0.01], 0.5, slide=s, normal=[1, 0], mu_contact=0.2
        )
        rec.log_goal(s.final_pose)
        rec.log_cone("c0", [0.0, 0.0], [-5.0, 5.0], 0.05)
        rec.log_cspace_set("s0", [[0, 0], [1, 0], [0, 1]])
        rec.log_results({"stop_time": s.stop_time}, text="x")
        rec.log_plan_path("exact", [[0, 0, 0], s.final_pose])
        rec.log_plan_subgoals("exact", [s.final_pose])
        rec.log_plan_cone("multitap", 1, [[0, 0], [-0.01, 0.02], [-0.01, -0.02]])
        rec.log_plan_results("exact", {"taps": 1}, text="plan")
        rec.log_diagnosis_trial("run", 0, "t0", {w: [[0, 0], [0.01, 0.0]] for w in schema.DIAGNOSIS_PATHS},
                                {"measured_speed": ([0.0, 0.01], [0.3, 0.2])}, {"nominal_rotation": 0.1})
        rec.log_diagnosis_summary("run", {"scale": 2.0}, "text")
        rec.log_experiment_goal("positioning", [0.01, 0.0, 0.17], 0.001, 0.017)
        rec.log_experiment_trial("positioning", "exact", "t000", [[0, 0, 0], [0.01, 0, 0.17]],
                                 [[0, 0, 0], [0.0101, 0, 0.17]], [[[0, 0, 0], [0.01, 0, 0.18]]],
                                 {"position_error": [0.01, 0.0]})
        rec.log_experiment_results("positioning", {"exact": {"taps_mean": 1.0}}, "report")
        poses = np.vstack([np.zeros(3), s.final_pose])
        rec.log_plan("nlp", [poses], margins=[0.1], ellipses=[[[0, 0], [0.01, 0], [0, 0.1]]])
        rec.log_ipopt("nlp", [(1.0, 0.1, 0.2), (0.5, 0.01, 0.02)])
    logged = {p for p in read(path) if not p.startswith("__")}
    unknown = sorted(p for p in logged if schema.entity_for(p) is None)
    assert not unknown
    assert all(any(e.matches(p) for p in logged) for e in schema.ENTITIES), "every schema row is exercised"
    readme = page("rerun.md")
    section = readme.split("## Entity paths", 1)[1].split("\n## ", 1)[0]
    table = set(re.findall(r"^\| `([^`]+)` \|", section, flags=re.MULTILINE))
    assert table == {e.pattern for e in schema.ENTITIES}
    assert schema.ITERATION in read(path)[schema.plan_ipopt("nlp", "inf_du")].timelines
    for root in (schema.PLAN, schema.DIAGNOSIS, schema.EXPERIMENT, "cspace/sets", "world/plan"):
        assert f"`{root}/" in readme


def test_several_recordings_at_once_and_bad_input(tmp_path, disk):
    s = slide(disk, [0.2, 0.0], 0.0)
    with Recording("a", save=tmp_path / "a.rrd") as a, Recording("b", save=tmp_path / "b.rrd") as b:
        a.log_slide(s)
        b.log_slide(s)
        b.log_slide(s)
        with pytest.raises(ValueError, match="one object per recording"):
            a.log_object(load_slider(SQUARE).body)
        with pytest.raises(ValueError, match="apex"):
            a.log_cone("x", [0.0], [0, 1], 0.1)
        with pytest.raises(ValueError, match="entity name"):
            a.log_cone("has space", [0, 0], [0, 1], 0.1)
        with pytest.raises(ValueError, match="tap index"):
            a.log_tap(-1, [0, 0, 0], [0, 0], [1, 0], 1.0)
    assert (
        read(tmp_path / "a.rrd")[schema.OBJECT].temporal * 2
        == read(tmp_path / "b.rrd")[schema.OBJECT].temporal
    )


def test_a_failed_run_leaves_no_file(tmp_path):
    path = tmp_path / "failed.rrd"
    with pytest.raises(RuntimeError), Recording("x", save=path):
        raise RuntimeError("solver blew up")
    assert not path.exists()


# --------------------------------------------------------------------------- the CLI
def test_cli_slide_rrd(tmp_path, capsys):
    path = tmp_path / "out.rrd"
    code = main(
        ["slide", str(DISK), "--v0", "0.5", "0", "--omega0", "10", "--rate", "60", "--rrd", str(path)]
    )
    out = capsys.readouterr().out
    assert code == 0 and f"rerun {path}" in out
    verify(path)
    rows = read(path)
    n = len(slide(load_slider(DISK), [0.5, 0.0], 10.0).sample(rate_hz=60).t)
    assert rows[schema.OBJECT].temporal == n
    assert rows[schema.SERIES_V].temporal == n and rows[schema.SERIES_OMEGA].temporal == n
    assert rows[schema.OBJECT_OUTLINE].static == 1
    assert rows[schema.result("stop_time")].temporal == 1 and rows[schema.RESULTS_SUMMARY].static == 1
    assert_every_view_holds_data(path, schema.TIME, {"3D": 2, "TimeSeries": 2, "TextDocument": 1})


def test_cli_inverse_rrd_logs_the_verified_slide_and_goal(tmp_path, capsys):
    path = tmp_path / "inv.rrd"
    code = main(
        [
            "inverse",
            str(DISK),
            "--distance",
            "0.02",
            "--rotation",
            "10deg",
            "--direction",
            "30deg",
            "--rrd",
            str(path),
            "--json",
        ]
    )
    assert code == 0 and '"recording"' in capsys.readouterr().out
    verify(path)
    rows = read(path)
    assert rows[schema.OBJECT].temporal > 5 and rows[schema.GOAL].temporal == 1
    assert rows[schema.result("lateral_error")].temporal == 1
    # the configuration plane measures x along --direction: the goal is (distance, rotation)
    goal = column(path, schema.CSPACE_GOAL, "Points3D:positions")[0][0]
    assert goal[:2] == pytest.approx([0.02, math.radians(10)], rel=1e-6)  # stored as float32
    end = column(path, schema.CSPACE_OBJECT, "Transform3D:translation")[-1][0]
    assert end[:2] == pytest.approx([0.02, math.radians(10)], rel=1e-6)


def test_cli_rrd_refuses_to_overwrite(tmp_path, capsys):
    path = tmp_path / "out.rrd"
    path.write_bytes(b"mine")
    argv = ["inverse", str(DISK), "--distance", "0.01", "--rotation", "3deg", "--rrd", str(path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "refusing to overwrite" in err and err.count("\n") == 1 and path.read_bytes() == b"mine"
    assert main(argv + ["--force"]) == 0
    verify(path)
    assert (
        main(["slide", str(DISK), "--v0", "1", "0", "--omega0", "0", "--rrd", str(tmp_path / "no" / "x.rrd")])
        == 2
    )
    assert "does not exist" in capsys.readouterr().err


def test_cli_spawn_without_a_display_warns_once_and_still_saves(tmp_path, capsys, monkeypatch):
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    path = tmp_path / "out.rrd"
    code = main(["slide", str(DISK), "--v0", "0.3", "0", "--omega0", "2", "--spawn", "--rrd", str(path)])
    err = capsys.readouterr().err
    assert code == 0
    assert err.count("\n") == 1 and "warning: --spawn: no display" in err and "Traceback" not in err
    verify(path)
    assert main(["slide", str(DISK), "--v0", "0.3", "0", "--omega0", "2", "--spawn"]) == 0
    assert capsys.readouterr().err.count("warning") == 1


@pytest.mark.parametrize("module", ["taptraj.viz.log", "taptraj.viz.recording"])
def test_docstring_examples_run(module):
    result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0


def test_physics_and_plain_commands_never_import_rerun():
    code = (
        "import sys, taptraj.model.sliding, taptraj.inverse.sliding, taptraj.config\n"
        "from taptraj.cli import main\n"
        f"main(['slide', {str(DISK)!r}, '--v0', '0.2', '0', '--omega0', '1', '--json'])\n"
        "assert not any(m == 'rerun' or m.startswith('rerun.') for m in sys.modules), 'rerun imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, timeout=60)
    for source in (ROOT / "taptraj" / "model").glob("*.py"):
        assert not re.search(r"^\s*(import|from)\s+rerun", source.read_text(), flags=re.MULTILINE), source


TAP = ROOT / "problems" / "disk_tap.yaml"


def test_cli_tap_rrd_holds_device_contact_impulse_and_slide(tmp_path, capsys):
    path = tmp_path / "tap.rrd"
    code = main(["tap", str(TAP), "--move", "0.01", "0.002", "3deg", "--round", "--rrd", str(path), "--json"])
    assert code == 0 and '"recording"' in capsys.readouterr().out
    verify(path)
    rows = read(path)
    for part in ("device", "contact", "impulse", "normal", "friction_cone", "path", "rest"):
        assert rows[schema.tap_part(0, part)].temporal == 1, part
    assert rows[schema.OBJECT].temporal > 5 and rows[schema.SERIES_V].temporal == rows[schema.OBJECT].temporal
    assert rows[schema.OBJECT_OUTLINE].static == 1 and rows[schema.GOAL].temporal == 1
    assert rows[schema.result("rounded_error_translation")].temporal == 1
    assert_every_view_holds_data(path, schema.TIME, {"3D": 2, "TimeSeries": 2, "TextDocument": 1})


def test_cli_cone_rrd_holds_cones_and_subgoal_sets(tmp_path, capsys):
    path = tmp_path / "cone.rrd"
    code = main(["cone", str(TAP), "--goal", "0.01", "10deg", "--rrd", str(path)])
    assert code == 0 and f"rerun {path}" in capsys.readouterr().out
    verify(path)
    rows = read(path)
    for name in ("start_pos_x", "start_neg_x", "goal_pos_x", "goal_neg_x"):
        assert rows[schema.cone(name)].temporal == 1, name
    assert any(e.startswith("cspace/sets/subgoals_") for e in rows)
    assert rows[schema.result("half_width")].temporal == 1
    # no slide: no velocity plots; the configuration plane first
    assert_every_view_holds_data(path, schema.TAP, {"3D": 1, "TextDocument": 1})


# --------------------------------------------------------------------------- layouts per command
def test_cli_solve_opens_on_time_with_the_plan_and_its_taps(tmp_path, capsys, monkeypatch):
    path = tmp_path / "plan.rrd"
    monkeypatch.setattr("taptraj.cli.COMMAND_SECONDS", 600.0)  # a loaded machine; the recording is the point
    assert main(["solve", str(ROOT / "problems" / "paper_positioning.yaml"), "--rrd", str(path)]) == 0
    assert_every_view_holds_data(path, schema.TIME, {"3D": 2, "TimeSeries": 2, "TextDocument": 1})
    rows = read(path)
    assert rows[schema.RESULTS_SUMMARY].static == 1 and rows[schema.plan_summary("exact")].static == 1


def test_an_nlp_plan_adds_ipopts_progress_and_the_margins(tmp_path, square):
    path = tmp_path / "nlp.rrd"
    s = slide(square, [0.3, 0.1], 4.0)
    progress = [(10.0, 1e-1, 1.0), (5.0, 1e-4, 1e-2), (4.9, 1e-9, 1e-7)]
    with Recording("solve", save=path) as rec:
        rec.log_plan("nlp", [np.vstack([np.zeros(3), s.final_pose])], margins=[0.002])
        rec.log_ipopt("nlp", progress[:2])
        rec.log_ipopt("nlp", progress[2:], start=2)  # a second solve continues the bars
        rec.log_tap(0, [-0.03, 0.0, 0.0], [-0.03, 0.0], [0.05, 0.01], 0.5, slide=s)
        rec.log_results({"taps": 1}, text="nlp: solved")
    assert_every_view_holds_data(path, schema.TIME,
                                 {"3D": 2, "TimeSeries": 3, "TextDocument": 1, "BarChart": 2})
    bars = column_static(path, schema.plan_ipopt_bars("nlp", "log10_inf_pr"), "BarChart:values")
    assert np.asarray(bars[-1][0]["buffer"]) == pytest.approx([-1, -4, -9])  # all three iterations, log10


def test_experiment_opens_on_tap_with_a_view_and_a_colour_per_variant(tmp_path, disk):
    path = tmp_path / "exp.rrd"
    start, goal = np.zeros(3), np.array([0.01, 0.0, 0.17])
    with Recording("experiment positioning", save=path) as rec:
        rec.log_object(disk.body)
        rec.log_experiment_goal("positioning", goal, 0.001, 0.017)
        for variant in ("exact", "conservative"):
            for trial in ("t000", "t001"):
                rec.log_experiment_trial("positioning", variant, trial, [start, goal], [start, goal],
                                         [[start, goal]], {"position_error": [0.01, 0.0], "heading_error": [0.17, 0.0]})
        rec.log_experiment_results("positioning", {"exact": {"taps_mean": 1.0}}, "report")
    assert_every_view_holds_data(path, schema.TAP, {"3D": 3, "TimeSeries": 2, "TextDocument": 1})
    rows = read(path)
    executed = schema.experiment_trial("positioning", "exact", "t000", "executed")
    assert rows[executed].timelines - {"log_time"} == {schema.TAP}  # no time 0 on the time timeline
    colours = {v: column(path, schema.experiment_trial("positioning", v, "t001", "executed"), "LineStrips3D:colors",
                         timeline=schema.TAP)[0] for v in ("exact", "conservative")}
    assert colours["exact"] != colours["conservative"]
    assert colours["exact"] == column(path, schema.experiment_trial("positioning", "exact", "t000", "executed"),
                                      "LineStrips3D:colors", timeline=schema.TAP)[0]


def test_diagnose_opens_on_time_with_profiles_residual_bars_and_the_report(tmp_path, disk):
    path = tmp_path / "diag.rrd"
    t = np.linspace(0.0, 0.1, 5)
    with Recording("diagnose", save=path) as rec:
        rec.log_object(disk.body)
        for k, trial in enumerate(("a", "b")):
            rec.log_diagnosis_trial("run", k, trial, {w: [[0, 0], [0.01, 0.001 * k]] for w in schema.DIAGNOSIS_PATHS},
                                    {f"{w}_{q}": (t, 0.3 - t) for w in schema.DIAGNOSIS_PATHS for q in ("speed", "omega")},
                                    {f"{w}_{c}": 0.1 * (k + 1) / (2 if w == "fitted" else 1) for w in ("nominal", "fitted")
                                     for c in ("translation", "lateral", "rotation")})
        rec.log_diagnosis_summary("run", {"scale": 2.0, "scale_sigma": 0.1}, "the report")
    assert_every_view_holds_data(path, schema.TIME, {"3D": 1, "TimeSeries": 2, "BarChart": 3, "TextDocument": 1})
    bars = column_static(path, schema.diagnosis_residual("run", "fitted_rotation"), "BarChart:values")
    assert np.asarray(bars[-1][0]["buffer"]) == pytest.approx([0.05, 0.1])  # one bar per trial, in order
    rows = read(path)
    assert rows[schema.diagnosis_path("run", "a", "measured")].static == 1
    assert rows[schema.diagnosis_report("run")].static == 1


def test_every_recording_command_has_its_layout():
    names = {m.split()[0] for f in (ROOT / "taptraj" / "cli").glob("*.py")
             for m in re.findall(r'open_recording\(args, f?"([^"]+)"', f.read_text())}
    assert names >= {"slide", "tap", "cone", "solve", "experiment", "diagnose"}
    assert names <= set(BLUEPRINTS), names - set(BLUEPRINTS)
