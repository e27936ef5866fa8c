"""The Python bindings, as a Python user drives them. Run from anywhere after
`pip install ./python`; the repository's scenes and fixtures are found
relative to this file."""

import json
import math
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import phpush

ROOT = Path(__file__).resolve().parents[2]
FIG1 = ROOT / "scenes" / "fig1" / "fig1.json"
FIXTURES = json.loads((ROOT / "tests" / "data" / "ripser_h0.json").read_text())
BIN = ROOT / "target" / "release" / "phpush"


def finite_deaths(dgm):
    assert dgm.shape[1] == 2
    assert np.all(dgm[:, 0] == 0.0), "every H0 class is born at 0"
    return dgm[np.isfinite(dgm[:, 1]), 1]


@pytest.mark.parametrize("case", FIXTURES, ids=[c["name"] for c in FIXTURES])
def test_h0_matches_ripsers_recorded_diagrams(case):
    x = np.array(case["points"], dtype=float)
    dgm = phpush.h0(x)
    assert dgm.dtype == np.float64
    # ripser.py's layout: the essential class last, with death inf.
    assert math.isinf(dgm[-1, 1])
    assert np.isfinite(dgm[:-1, 1]).all()
    deaths = finite_deaths(dgm)
    assert np.all(np.diff(deaths) >= 0), "deaths ascending"
    expected = np.array(case["deaths"], dtype=float)
    assert deaths.shape == expected.shape
    np.testing.assert_allclose(deaths, expected, atol=2e-6, rtol=0)


def test_h0_matches_ripser_itself_on_fresh_clouds():
    ripser = pytest.importorskip("ripser").ripser
    rng = np.random.default_rng(7)
    clouds = [
        rng.random((300, 2)),
        np.round(rng.random((200, 2)) * 8) / 8,  # ties and duplicates
        np.c_[np.linspace(0, 1, 50), np.zeros(50)],  # collinear
    ]
    for x in clouds:
        ours = phpush.h0(x)
        theirs = ripser(x, maxdim=0)["dgms"][0]
        # ripser's duplicate points come out at ~1e-8 instead of 0; those are
        # the zero-length bars it means to drop.
        theirs = theirs[theirs[:, 1] > 2e-6]
        assert ours.shape == theirs.shape
        np.testing.assert_allclose(np.sort(ours[:, 1]), np.sort(theirs[:, 1]), atol=2e-6, rtol=0)


def test_h0_takes_lists_and_refuses_bad_shapes():
    assert phpush.h0([[0, 0], [1, 0], [3, 0]]).tolist() == [[0, 1], [0, 2], [0, math.inf]]
    assert phpush.h0(np.zeros((0, 2))).shape == (0, 2)
    with pytest.raises(ValueError, match=r"\(n, 2\)"):
        phpush.h0(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="not finite"):
        phpush.h0([[0, 0], [math.nan, 1]])


def test_scenes_load_from_files_and_dicts_with_the_loaders_checks():
    scene = phpush.load_scene(str(FIG1))
    assert scene.obstacles.shape == (11, 2)
    d = scene.to_dict()
    again = phpush.Scene.from_dict(d)
    assert again.content_hash == scene.content_hash
    assert again.target == scene.target
    bad = dict(d, object_radius=-1)
    with pytest.raises(ValueError, match="object_radius must be a positive"):
        phpush.Scene.from_dict(bad)
    with pytest.raises(OSError, match="nowhere.json"):
        phpush.load_scene("nowhere.json")


def test_inspect_gives_the_region_and_its_h0():
    scene = phpush.load_scene(str(FIG1))
    info = phpush.inspect(scene)
    blockers = info["path_region"]["obstacles"]
    assert blockers
    pts = scene.obstacles[blockers]
    np.testing.assert_allclose(finite_deaths(phpush.h0(pts)), info["h0_deaths"], atol=1e-12)
    assert len(info["pushes"]) == len(info["candidate_radii"])


def test_solve_gives_the_report_the_cli_prints():
    scene = phpush.load_scene(str(FIG1))
    report = phpush.solve(scene, planner="phia+", backend="cpu")
    assert report.status == "solved"
    assert report.evaluator == "3d"
    pushes = report.actions
    assert pushes and all(len(a.waypoints) >= 2 for a in pushes)
    assert pushes[-1].obstacles_after is not None
    ours = report.to_dict()
    if not BIN.exists():
        pytest.skip(f"{BIN} is not built (cargo build --release)")
    out = subprocess.run(
        [BIN, "solve", FIG1, "--planner", "phia+", "--backend", "cpu", "--json"],
        capture_output=True,
        text=True,
    )
    cli = json.loads(out.stdout)
    for d in (ours, cli):
        d.pop("planning_time_s")
        d.pop("scene")
    assert ours == cli


def test_solve_runs_trials_under_noise():
    scene = phpush.load_scene(str(FIG1))
    report = phpush.solve(
        scene, planner="phia+", backend="cpu", pose_noise=0.005, actuation_noise=0.005, trials=4
    )
    d = report.to_dict()
    assert d["trials"] == 4
    assert report.success_rate == d["successes"] / 4


def test_bad_options_raise_the_clis_messages():
    scene = phpush.load_scene(str(FIG1))
    with pytest.raises(ValueError, match="unknown planner"):
        phpush.solve(scene, planner="nope")
    with pytest.raises(ValueError, match="--time-limit must be"):
        phpush.solve(scene, time_limit=-1.0)
    with pytest.raises(ValueError, match="backend must be"):
        phpush.solve(scene, backend="tpu")
    with pytest.raises(ValueError, match="--trials must be at least 1"):
        phpush.solve(scene, trials=0, pose_noise=0.005)


@pytest.mark.parametrize(
    "case", json.loads((ROOT / "tests" / "data" / "bad_options.json").read_text())
)
def test_each_bad_option_raises_the_message_the_library_and_cli_give(case):
    # tests/options.rs checks the same cases against the library and the CLI.
    scene = phpush.load_scene(str(FIG1))
    with pytest.raises(ValueError) as e:
        phpush.solve(scene, backend="cpu", **{case["option"]: case["value"]})
    assert str(e.value).startswith(case["message"])


def test_unknown_keywords_are_an_error_naming_them():
    scene = phpush.load_scene(str(FIG1))
    with pytest.raises(ValueError, match="time_limt"):
        phpush.solve(scene, time_limt=5.0)
    with pytest.raises(ValueError, match="tpu"):
        phpush.bench([str(ROOT / "scenes" / "simple")], backend="tpu")


def test_every_planner_of_the_table_runs_by_name_as_the_cli_runs_it():
    # The list comes from the library's table, so a planner cannot be
    # missing here and present in the CLI (tests/options.rs checks the CLI).
    names = phpush.planners()
    assert "phis+" in names and len(names) == len(set(names))
    help_text = subprocess.run([str(BIN), "bench", "--help"], capture_output=True, text=True).stdout
    scene = phpush.load_scene(str(FIG1))
    for name in names:
        assert name in help_text
        report = phpush.solve(scene, planner=name, backend="cpu")
        assert report.planner == name


def test_planning_releases_the_gil():
    # While a bench plans in a thread, this thread keeps running Python: with
    # the GIL held it could not count at all until the bench returned.
    box = {}

    def work(tmp):
        box["done"] = phpush.bench(
            [str(ROOT / "scenes" / "papallas")],
            out=str(tmp / "r.jsonl"),
            planners=["phis+"],
            backend="cpu",
            jobs=1,
        )

    import tempfile

    with tempfile.TemporaryDirectory() as d:
        t = threading.Thread(target=work, args=(Path(d),))
        t.start()
        ticks = 0
        while t.is_alive():
            ticks += 1
            threading.Event().wait(0.001)
        t.join()
    assert len(box["done"]["reports"]) == 10
    assert ticks > 20, f"the main thread ran only {ticks} times while planning"


def test_bench_writes_resumes_and_summarises(tmp_path):
    out = tmp_path / "results.jsonl"
    scenes = [str(ROOT / "scenes" / "simple")]
    done = phpush.bench(scenes, out=str(out), planners=["phia", "ooa"], backend="cpu", jobs=2)
    assert len(done["reports"]) == 20
    lines = out.read_text().splitlines()
    assert len(lines) == 20
    assert [json.loads(line)["planner"] for line in lines[:2]] == ["phia", "ooa"]
    rows = done["table"]
    assert {r["planner"] for r in rows} == {"phia", "ooa"}
    ok = sum(r.success for r in done["reports"] if r.planner == "phia")
    assert [r["success_rate"] for r in rows if r["planner"] == "phia"] == [ok / 10]
    assert "| simple | phia |" in done["markdown"]
    again = phpush.bench(scenes, out=str(out), planners=["phia", "ooa"], backend="cpu", resume=True)
    assert [r.to_dict()["scene_hash"] for r in again["reports"]] == [
        json.loads(line)["scene_hash"] for line in lines
    ]
    with pytest.raises(ValueError, match="names phia twice"):
        phpush.bench(scenes, out=str(out), planners=["phia", "phia"])
    with pytest.raises(ValueError, match="no scene files"):
        phpush.bench([str(tmp_path)], out=str(tmp_path / "x.jsonl"))


def test_export_replays_to_the_plans_waypoints_within_arm_speed():
    scene = phpush.load_scene(str(FIG1))
    report = phpush.solve(scene, planner="phia+", backend="cpu")
    x0, y0, z0, yaw = 1.193, -0.339, 0.7, 0.3
    traj = phpush.export(report, scene, (x0, y0, z0, yaw), rate=50)
    assert traj.shape[1] == 6
    t, x, y = traj[:, 0], traj[:, 1], traj[:, 2]
    assert np.all(np.diff(t) > 0)
    # Back to the shelf frame, every plan waypoint is a waypoint sample.
    c, s = math.cos(-yaw), math.sin(-yaw)
    sx = c * (x - x0) - s * (y - y0)
    sy = s * (x - x0) + c * (y - y0)
    marked = np.c_[sx, sy][traj[:, 5] == 1.0]
    for a in report.actions:
        for w in a.waypoints:
            assert np.min(np.hypot(*(marked - w).T)) < 1e-9
    speed = np.hypot(np.diff(x), np.diff(y)) / np.diff(t)
    arm_speed = scene.arm["speed"]
    assert speed.max() <= arm_speed * (1 + 1e-9)
    other = phpush.Scene.from_dict(dict(scene.to_dict(), target=[0.5, 0.3]))
    with pytest.raises(ValueError, match="another scene"):
        phpush.export(report, other, (0, 0, 0, 0))


def test_model_noise_reaches_the_trials_and_the_particles():
    scene = phpush.load_scene(str(FIG1))
    r = phpush.solve(scene, planner="rphis", backend="cpu", model_noise=0.25,
                     belief_model_noise=0.1, trials=2).to_dict()
    assert r["noise"]["model"] == 0.25
    assert r["run"]["settings"]["belief_model_noise"] == 0.1
    assert r["trials"] == 2


def test_picks_are_keywords_and_their_removals_are_in_the_actions():
    # random-029: phis+ does not clear it by pushing; suction picks the blockers.
    scene = phpush.load_scene(str(ROOT / "scenes" / "random" / "random-029.json"))
    report = phpush.solve(
        scene, planner="phis+", backend="cpu", primitives="push,pick", tool="suction"
    )
    assert report.success
    picks = [a for a in report.actions if a.primitive == "pick"]
    assert picks and picks[0].removed_after == picks[0].objects
    assert report.to_dict()["run"]["settings"]["tool"] == "suction"
    with pytest.raises(ValueError, match="--primitives"):
        phpush.solve(scene, planner="phis+", backend="cpu", primitives="pick")


def test_phis_plus_is_checked_in_3d_by_default_and_verify_is_a_keyword():
    scene = phpush.load_scene(str(FIG1))
    checked = phpush.solve(scene, planner="phis+", backend="cpu").to_dict()
    assert checked["plan_probability_3d"] == 1.0
    assert checked["run"]["settings"]["verify"] == "auto"
    plain = phpush.solve(scene, planner="phis+", backend="cpu", verify="none").to_dict()
    assert "plan_probability_3d" not in plain
    with pytest.raises(ValueError, match="--verify"):
        phpush.solve(scene, planner="phis+", backend="cpu", verify="4d")


def _page_data(html):
    start = html.index('id="phpush-data">') + len('id="phpush-data">')
    return json.loads(html[start : html.index("</script>", start)])


def test_a_report_is_a_page_with_its_card_and_plan(tmp_path):
    scene = phpush.load_scene(str(FIG1))
    report = phpush.solve(scene, planner="phia+")
    path = tmp_path / "one.html"
    html = report.to_html(str(path))
    assert path.read_text() == html
    data = _page_data(html)
    (pair,) = data["pairs"]
    assert pair["planner"] == "phia+" and pair["success"] == report.success
    assert len(pair["actions"]) == len(report.actions)
    assert data["scenes"][pair["scene"]]["name"] == scene.name
    # The states drawn are the report's own.
    for a, b in zip(pair["actions"], report.to_dict()["actions"]):
        assert a["state"]["t"] == pytest.approx(b["state_after"]["target"], abs=1e-4)
    # A bench's reports know their scenes too.
    out = tmp_path / "r.jsonl"
    done = phpush.bench([str(ROOT / "scenes" / "fig1")], out=str(out), planners=["ooa"])
    (one,) = done["reports"]
    assert _page_data(one.to_html())["pairs"][0]["scene"] == 0


def test_record_is_a_keyword_that_needs_the_rerun_build(tmp_path):
    scene = phpush.load_scene(str(FIG1))
    path = tmp_path / "ep.rrd"
    try:
        phpush.solve(scene, planner="ooa", record=str(path))
    except ValueError as e:
        # The default build: it says how to get one that records, and
        # writes nothing.
        assert "--features rerun" in str(e)
        assert not path.exists()
    else:
        assert path.stat().st_size > 0
        with pytest.raises(ValueError, match="ends in .rrd"):
            phpush.solve(scene, planner="ooa", record=str(tmp_path / "ep.txt"))
