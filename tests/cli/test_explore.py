"""`walkassist explore`: the catalogue, the page's numbers against evaluate_design and the batched
objective, dragging, validation, saving and loading, the landscape, the HTTP server (security, bad
requests, a small load), and the page in a real headless Chromium (the operating system's, driven by
Playwright): drag a band end, the displayed reduction against evaluate_design, the normative gait,
saving and the CLI, two independent tabs, bad values, the landscape click, comparing, exporting."""

import contextlib
import http.client
import json
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from tests.cli.test_cli import assert_one_line_error, invoke

from walkassist import HumanModel
from walkassist.cli.explore import Explorer, PageDesign, build_catalogue
from walkassist.cli.explore.server import is_loopback, listen
from walkassist.device import Design, DesignSpace
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.core.labels import reduction_words
from walkassist.errors import InputError
from walkassist.gait import Gait, normative
from walkassist.optimize import (BatchObjective, evaluate_design, load_placement, optimize_placement,
                                 optimize_stiffness, placement_landscape)

#: Resolution of the landscapes the tests store or compute (cells per u axis): coarse, so they stay fast.
RESOLUTION = 5
DESIGN = {"u1": 0.5, "v1_m": 0.03, "u2": 0.72, "v2_m": 0.02, "stiffness_N_per_m": 6000.0, "d_s": -0.3}


def make_study(root: Path) -> Path:
    """A study folder as `walkassist reproduce` lays it out, without solving a gait: synthetic gaits at
    1.1 and 1.3 m/s, the normative adult's, a quick step 1 and step 2 and a stored landscape."""
    model = HumanModel()
    gaits = {v: synthetic_gait(model, v, frames=41, seed=1) for v in (1.1, 1.3)}
    for v, gait in gaits.items():
        gait.save(root / f"gait_{v:.2f}")
        normative(model, v).save(root / "normative_gaits" / f"gait_{v:.2f}")
    placement = optimize_placement(gaits[1.3])
    placement.save(root / "placement")
    optimize_stiffness(list(gaits.values()), placement, grid=11, maxfev=40).save(root / "stiffness")
    landscape = placement_landscape(gaits[1.3], placement.stiffness, resolution=RESOLUTION)
    (root / "landscape").mkdir()
    (root / "landscape" / "landscape.json").write_text(json.dumps(landscape.as_dict()))
    return root


@contextlib.contextmanager
def explore_server(*args, timeout: float = 120.0, preexec_fn=None):
    """`walkassist explore ARGS --no-browser` in a child process; yields ``(process, base URL)``.
    ``preexec_fn``: the ``interruptible`` fixture's, for a server the test stops with SIGINT."""
    process = subprocess.Popen([sys.executable, "-m", "walkassist.cli", "explore", *map(str, args), "--no-browser"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=preexec_fn)
    lines = []
    reader = threading.Thread(target=lambda: lines.append(process.stdout.readline()), daemon=True)
    reader.start()
    reader.join(timeout)
    try:
        match = re.search(r"http://\S+/", lines[0]) if lines else None
        if match is None:
            process.kill()
            raise AssertionError(f"no address printed: {lines!r}, stderr {process.communicate()[1]!r}")
        yield process, match.group(0)
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def request(url: str, path: str, payload=None, headers=None, method=None):
    """``(status, answer)`` of one request (JSON answer, or the text when it is not JSON)."""
    host, port = re.match(r"http://([^:/]+):(\d+)/", url).groups()
    connection = http.client.HTTPConnection(host, int(port), timeout=120)
    body = None if payload is None else (payload if isinstance(payload, bytes) else json.dumps(payload).encode())
    sent = {"Content-Type": "application/json"} if body is not None else {}
    connection.request(method or ("GET" if body is None else "POST"), path, body, {**sent, **(headers or {})})
    response = connection.getresponse()
    text = response.read().decode("utf-8", "replace")
    connection.close()
    try:
        return response.status, json.loads(text)
    except ValueError:
        return response.status, text


def memory_kib(pid: int) -> int:
    """Resident memory of a process, KiB (Linux /proc)."""
    status = Path(f"/proc/{pid}/status").read_text()
    return int(re.search(r"VmRSS:\s+(\d+)", status).group(1))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return make_study(tmp_path_factory.mktemp("explore") / "study")


@pytest.fixture(scope="module")
def explorer(study, tmp_path_factory):
    designs = tmp_path_factory.mktemp("designs") / "designs"
    return Explorer(build_catalogue([study], designs), landscape_resolution=RESOLUTION)


def gait_id(explorer, folder_name: str, normative_gait: bool = False) -> str:
    for entry in explorer.catalogue.gaits:
        if entry.folder is not None and entry.folder.name == folder_name \
                and (entry.folder.parent.name == "normative_gaits") == normative_gait:
            return entry.id
    raise KeyError(folder_name)


# ------------------------------------------------------------------------------ catalogue
def test_catalogue_lists_the_study_gaits_designs_and_landscape(explorer, study):
    view = explorer.catalogue_view()
    sources = sorted((g["source"], g["speed_m_s"]) for g in view["gaits"])
    assert sources == [("normative", 1.1), ("normative", 1.3), ("predicted", 1.1), ("predicted", 1.3)]
    assert [g["stored_landscape"] for g in view["gaits"]].count(True) == 1
    assert {d["id"] for d in view["designs"]} == {"s0:placement", "s0:stiffness:speed_specific",
                                                  "s0:stiffness:general"}
    # the page starts on the study's step-1 design, on the gait it was optimized on
    placement = load_placement(study / "placement")
    start = view["start_design"]
    assert (start["u1"], start["v2_m"], start["d_s"]) == (placement.u1, placement.v2, placement.d_s)
    assert explorer.catalogue.gait(view["start_gait"]).folder == study / "gait_1.30"


def test_a_gait_folder_alone_gets_the_normative_adult_at_its_speed(study, tmp_path):
    catalogue = build_catalogue([study / "gait_1.10"], tmp_path / "designs")
    assert [(e.gait.source, e.gait.speed, e.folder is None) for e in catalogue.gaits] == [
        ("predicted", 1.1, False), ("normative", 1.1, True)]
    normative_gait = catalogue.gaits[1].gait
    assert np.array_equal(normative_gait.q, normative(HumanModel(), 1.1).q)


@pytest.mark.parametrize("make, needle", [(lambda p: p, "a study folder"),
                                          (lambda p: (p / "gait.txt").write_text("x") and p, "a study folder")])
def test_a_folder_that_is_no_run_is_refused(tmp_path, make, needle):
    with pytest.raises(InputError, match=needle):
        build_catalogue([make(tmp_path)], tmp_path / "designs")


def test_cli_refuses_a_folder_that_is_no_run_in_one_line(tmp_path):
    result = invoke("explore", str(tmp_path), "--no-browser")
    assert_one_line_error(result, 2, "RUN", "a study folder")
    assert_one_line_error(invoke("explore"), 2, "Missing argument 'RUN...'")


def test_without_the_explore_extra_the_cli_says_how_to_install_it(study, monkeypatch):
    monkeypatch.delitem(sys.modules, "walkassist.cli.explore.server", raising=False)
    for name in [m for m in sys.modules if m.split(".")[0] in ("starlette", "uvicorn")] + ["starlette", "uvicorn"]:
        monkeypatch.setitem(sys.modules, name, None)  # as if not installed
    result = invoke("explore", str(study), "--no-browser")
    assert_one_line_error(result, 1, "needs the [explore] extra", "missing starlette",
                          "pip install 'walkassist[explore]'")


# ------------------------------------------------------------------------------ the numbers
def test_evaluate_is_evaluate_design_and_agrees_with_the_batched_objective(explorer, rng):
    for folder, normative_gait in (("gait_1.30", False), ("gait_1.10", True)):
        entry = explorer.catalogue.gait(gait_id(explorer, folder, normative_gait))
        batch = BatchObjective(entry.gait)
        for row in rng.uniform([0.0, -0.05, 0.0, -0.05, -1.0, 0.0], [1.0, 0.05, 1.0, 0.05, 1.0, 20000.0], (6, 6)):
            design = dict(zip(("u1", "v1_m", "u2", "v2_m", "d_s", "stiffness_N_per_m"), row.tolist()))
            shown = explorer.evaluate(entry.id, design)
            reference = evaluate_design(entry.gait, Design(*row))
            assert shown["reduction_pct"] == reference.reduction_pct
            assert shown["per_joint_assisted_W"] == reference.assisted.objective_per_joint
            # an independent implementation of Eq. 2 (per-frame polynomial coefficients)
            assert shown["objective_assisted_W"] == pytest.approx(float(batch.evaluate(*row)[0]), rel=1e-10)


def test_free_length_in_metres_is_worn_as_given_on_both_legs(explorer):
    gid = gait_id(explorer, "gait_1.30")
    gait = explorer.catalogue.gait(gid).gait
    design = {**DESIGN, "d_s": None, "free_length_m": 0.31}
    shown = explorer.evaluate(gid, design)
    assert [s["free_length_m"] for s in shown["springs"]] == [0.31, 0.31]
    batch = BatchObjective(gait)
    expected = batch.evaluate(DESIGN["u1"], DESIGN["v1_m"], DESIGN["u2"], DESIGN["v2_m"], 0.0,
                              DESIGN["stiffness_N_per_m"], free_length=0.31)[0]
    assert shown["objective_assisted_W"] == pytest.approx(float(expected), rel=1e-10)


def test_zero_stiffness_changes_nothing(explorer):
    gid = gait_id(explorer, "gait_1.30")
    shown = explorer.evaluate(gid, {**DESIGN, "stiffness_N_per_m": 0.0})
    assert shown["reduction_pct"] == 0.0
    assert shown["human_moments_Nm"] == explorer.gait_view(gid)["joint_moments_Nm"]
    assert all(max(map(abs, m)) == 0.0 for m in shown["device_moments_Nm"].values())
    assert all(max(s["force_N"]) == 0.0 for s in shown["springs"])


def test_device_moment_is_the_spring_force_times_its_moment_arm(explorer):
    """The hip's device moment equals F dl/dq_hip, with dl/dq from finite differences of the length."""
    gid = gait_id(explorer, "gait_1.30")
    gait = explorer.catalogue.gait(gid).gait
    shown = explorer.evaluate(gid, DESIGN)
    right = evaluate_design(gait, Design(*(DESIGN[k] for k in ("u1", "v1_m", "u2", "v2_m", "d_s",
                                                                 "stiffness_N_per_m")))).springs[0]
    model = gait.model
    hip = model.coordinate_names.index("hip_flexion_r")
    step = 1e-6

    def length(q):
        p1 = model.point_kinematics(right.body1, right.point1, q)[0]
        p2 = model.point_kinematics(right.body2, right.point2, q)[0]
        return np.linalg.norm(p2 - p1, axis=1)

    up, down = gait.q.copy(), gait.q.copy()
    up[:, hip] += step
    down[:, hip] -= step
    dl_dq = (length(up) - length(down)) / (2 * step)
    force = np.array(shown["springs"][0]["force_N"])
    # figures' convention: hip extension positive, i.e. -tau_hip_flexion; tau_human = tau_gait + F dl/dq
    assert np.array(shown["device_moments_Nm"]["hip"]) == pytest.approx(force * dl_dq, abs=2e-6)  # curves to 1e-6


def test_spring_ends_are_the_attachment_points_on_the_moving_body(explorer):
    gid = gait_id(explorer, "gait_1.30")
    gait = explorer.catalogue.gait(gid).gait
    shown = explorer.evaluate(gid, DESIGN)
    for spring in shown["springs"]:
        ends = np.array(spring["end2_m"]) - np.array(spring["end1_m"])
        assert np.linalg.norm(ends, axis=1) == pytest.approx(spring["length_m"], abs=3e-6)  # curves to 1e-6 m
    space = DesignSpace(gait.model)
    body, point = space.point(DESIGN["u1"], DESIGN["v1_m"], "l")
    np.testing.assert_allclose(shown["springs"][1]["end1_m"], gait.model.point_kinematics(body, point, gait.q)[0],
                               rtol=0, atol=1e-6)


# ------------------------------------------------------------------------------ dragging
def test_locate_returns_the_design_point_under_the_pointer(explorer, rng):
    gid = gait_id(explorer, "gait_1.30")
    gait = explorer.catalogue.gait(gid).gait
    space = DesignSpace(gait.model)
    frames = len(gait.time)
    for u, v in zip(rng.uniform(0.0, 1.0, 30), rng.uniform(-0.05, 0.05, 30)):
        frame = int(rng.integers(frames))
        for leg in ("r", "l"):
            body, point = space.point(u, v, leg)
            ground = gait.model.point_kinematics(body, point, gait.q[frame:frame + 1])[0][0]
            found = explorer.locate(gid, leg, frame, ground)
            # the map is one-to-one except where bodies meet; there the point is the same in the ground
            again = gait.model.point_kinematics(*space.point(*found, leg), gait.q[frame:frame + 1])[0][0]
            assert np.linalg.norm(again - ground) < 1e-9


def test_a_pointer_beyond_the_design_space_stops_at_its_edge(explorer):
    gid = gait_id(explorer, "gait_1.30")
    gait = explorer.catalogue.gait(gid).gait
    x = gait.q[0, gait.model.coordinate_names.index("pelvis_tx")]
    u, v = explorer.locate(gid, "r", 0, np.array([x, 5.0]))  # far above the head: the neck end of the trunk
    assert u == 1.0 and abs(v) <= 0.05
    u, v = explorer.locate(gid, "r", 0, np.array([x + 0.3, 1.2]))  # 30 cm in front of the trunk
    assert v == 0.05 and 0.8 <= u <= 1.0


def test_drag_moves_one_end_and_evaluates_there(explorer):
    gid = gait_id(explorer, "gait_1.30")
    gait = explorer.catalogue.gait(gid).gait
    space = DesignSpace(gait.model)
    body, point = space.point(0.3, 0.01, "r")
    ground = gait.model.point_kinematics(body, point, gait.q[7:8])[0][0]
    shown = explorer.evaluate(gid, DESIGN, {"end": 2, "leg": "r", "frame": 7, "x_m": ground[0], "y_m": ground[1]})
    assert shown["design"]["u2"] == pytest.approx(0.3, abs=1e-12)
    assert shown["design"]["v2_m"] == pytest.approx(0.01, abs=1e-12)
    assert shown["design"]["u1"] == DESIGN["u1"]
    moved = {**DESIGN, "u2": shown["design"]["u2"], "v2_m": shown["design"]["v2_m"]}
    assert shown["reduction_pct"] == explorer.evaluate(gid, moved)["reduction_pct"]


# ------------------------------------------------------------------------------ bad values
@pytest.mark.parametrize("change, field", [
    ({"u1": 1.5}, "u1"), ({"u2": -0.1}, "u2"), ({"v1_m": 0.06}, "v1"), ({"d_s": 2.0}, "d_s"),
    ({"stiffness_N_per_m": -1.0}, "stiffness"), ({"u1": "0.5"}, "u1"), ({"u1": True}, "u1"),
    ({"u1": None}, "u1"), ({"d_s": None}, "design"), ({"free_length_m": 0.3}, "design"),
    ({"d_s": None, "free_length_m": 0.0}, "free_length_m"), ({"d_s": None, "free_length_m": "x"}, "free_length_m"),
])
def test_bad_design_values_are_refused_naming_the_field(explorer, change, field):
    with pytest.raises(InputError, match=f"^{field}"):
        explorer.evaluate(gait_id(explorer, "gait_1.30"), {**DESIGN, **change})


@pytest.mark.parametrize("drag, field", [
    ({"end": 3}, "drag.end"), ({"leg": "x"}, "drag.leg"), ({"frame": 10_000}, "drag.frame"),
    ({"frame": 1.5}, "drag.frame"), ({"x_m": float("nan")}, "drag.x_m"), ({"y_m": "up"}, "drag.y_m"),
])
def test_bad_drags_are_refused_naming_the_field(explorer, drag, field):
    with pytest.raises(InputError, match=f"^{re.escape(field)}"):
        explorer.evaluate(gait_id(explorer, "gait_1.30"), DESIGN,
                          {"end": 1, "leg": "r", "frame": 0, "x_m": 0.0, "y_m": 1.0, **drag})


def test_unknown_gaits_and_designs_are_refused(explorer, study):
    for bad in ("g99", "../gait_1.30", str(study / "gait_1.30"), None):
        with pytest.raises(InputError, match="^gait"):
            explorer.evaluate(bad, DESIGN)
    for bad in ("saved:../placement", str(study / "placement"), "s0:nothing"):
        with pytest.raises(InputError, match="^design"):
            explorer.load_design(bad, gait_id(explorer, "gait_1.30"))


# ------------------------------------------------------------------------------ saving and loading
def test_saved_design_evaluates_to_the_same_number_from_the_cli(explorer, study):
    gid = gait_id(explorer, "gait_1.30", normative_gait=True)
    for name, design, extra in (("hip-band", DESIGN, ()),
                                ("hip-band-m", {**DESIGN, "d_s": None, "free_length_m": 0.3}, ("general",))):
        saved = explorer.save(gid, design, name)
        folder = Path(saved["folder"])
        assert folder.parent == explorer.catalogue.designs_folder
        args = ["evaluate", "--gait", str(study / "normative_gaits" / "gait_1.30"), "--placement", str(folder)]
        if extra:
            args += ["--stiffness", str(folder), "--design", "general"]
        assert saved["command"] == "walkassist " + " ".join(args)
        result = invoke(*args)
        assert result.exit_code == 0, result.output
        # the CLI words the change with two decimals ("4.12 % less", or "adds 0.31 %")
        assert reduction_words(explorer.evaluate(gid, design)["reduction_pct"], 2) in result.stdout
        # and it loads back as it was saved
        loaded = explorer.load_design(f"saved:{name}", gid).as_json()
        assert loaded == PageDesign.from_json(design).as_json()
    assert {d["id"] for d in explorer.catalogue_view()["designs"]} >= {"saved:hip-band", "saved:hip-band-m"}


def test_saving_never_overwrites_unless_asked(explorer):
    gid = gait_id(explorer, "gait_1.30")
    explorer.save(gid, DESIGN, "once")
    before = load_placement(explorer.catalogue.designs_folder / "once")
    with pytest.raises(InputError, match="^name"):
        explorer.save(gid, {**DESIGN, "u1": 0.45}, "once")
    assert load_placement(explorer.catalogue.designs_folder / "once") == before
    explorer.save(gid, {**DESIGN, "u1": 0.45}, "once", overwrite=True)
    assert load_placement(explorer.catalogue.designs_folder / "once").u1 == 0.45
    # a folder that is not a saved design is never replaced, even when asked
    other = explorer.catalogue.designs_folder / "notes"
    other.mkdir()
    (other / "mine.txt").write_text("keep")
    with pytest.raises(InputError, match="saved design"):
        explorer.save(gid, DESIGN, "notes", overwrite=True)
    assert (other / "mine.txt").read_text() == "keep"
    assert not [p for p in explorer.catalogue.designs_folder.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("name", ["../escape", "/tmp/escape", "a/b", ".hidden", "..", "", "x" * 65, 7, None])
def test_save_names_that_are_not_one_folder_name_are_refused(explorer, name, tmp_path):
    with pytest.raises(InputError, match="^name"):
        explorer.save(gait_id(explorer, "gait_1.30"), DESIGN, name)
    assert not Path("/tmp/escape").exists() and not (explorer.catalogue.designs_folder.parent / "escape").exists()


def test_loading_the_study_designs(explorer, study):
    g13, g11 = gait_id(explorer, "gait_1.30"), gait_id(explorer, "gait_1.10")
    record = json.loads((study / "stiffness" / "stiffness.json").read_text())
    specific = explorer.load_design("s0:stiffness:speed_specific", g11)
    entry = next(d for d in record["speed_specific"] if d["speed_m_s"] == 1.1)
    assert (specific.free_length_mode, specific.d_s, specific.stiffness) == ("d_s", entry["d_s"],
                                                                            entry["stiffness_N_per_m"])
    general = explorer.load_design("s0:stiffness:general", g13)
    assert (general.free_length_mode, general.free_length) == ("metres", record["general"]["free_length_m"])
    # on its own gaits the speed-specific design gives the stored Eq. 2
    shown = explorer.evaluate(g11, specific.as_json())
    assert shown["objective_assisted_W"] == pytest.approx(entry["objective_W"], rel=1e-9)


def test_a_speed_specific_design_needs_a_gait_at_one_of_its_speeds(study, tmp_path):
    synthetic_gait(HumanModel(), 1.2, frames=61, seed=2).save(tmp_path / "gait_1.20")
    explorer = Explorer(build_catalogue([study, tmp_path / "gait_1.20"], tmp_path / "designs"), RESOLUTION)
    other = next(e.id for e in explorer.catalogue.gaits if e.folder == tmp_path / "gait_1.20")
    with pytest.raises(InputError, match=r"^gait speed = 1\.2 is invalid: a speed of the speed-specific designs"):
        explorer.load_design("s0:stiffness:speed_specific", other)
    assert explorer.load_design("s0:stiffness:general", other).free_length_mode == "metres"


# ------------------------------------------------------------------------------ landscape
def test_landscape_stored_or_computed_and_its_cells_are_designs(explorer):
    gid = gait_id(explorer, "gait_1.30")
    stored = explorer.landscape(gid)
    assert stored["origin"].startswith("stored")
    computed = explorer.landscape(gid, 4000.0)
    assert computed["origin"].startswith(f"computed at resolution {RESOLUTION}")
    assert explorer.landscape(gid, 4000.0) is computed  # kept
    for land in (stored, computed):
        grid = np.array(land["reduction_pct"], dtype=float)
        i, j = np.unravel_index(np.nanargmax(grid), grid.shape)
        cell = {key: land[key][i][j] for key in ("u1", "v1_m", "u2", "v2_m", "d_s")}
        shown = explorer.evaluate(gid, {**cell, "stiffness_N_per_m": land["stiffness_N_per_m"]})
        assert shown["reduction_pct"] == pytest.approx(grid[i, j], abs=1e-9)
    with pytest.raises(InputError, match="^stiffness"):
        explorer.landscape(gid, -5.0)


# ------------------------------------------------------------------------------ the server
@pytest.fixture(scope="module")
def server(study, tmp_path_factory):
    designs = tmp_path_factory.mktemp("served") / "designs"
    with explore_server(study, "--designs", designs, "--landscape-resolution", RESOLUTION) as (process, url):
        yield process, url, designs


def test_server_binds_loopback_on_a_free_port_and_serves_the_page(server):
    process, url, _ = server
    assert re.fullmatch(r"http://127\.0\.0\.1:\d+/", url)
    status, page = request(url, "/")
    assert status == 200 and "walkassist explore" in page
    status, catalogue = request(url, "/api/catalogue")
    assert status == 200 and len(catalogue["gaits"]) == 4
    host, port = re.match(r"http://([^:/]+):(\d+)/", url).groups()
    connection = http.client.HTTPConnection(host, int(port), timeout=60)
    connection.request("GET", "/vendor/plotly.min.js")
    response = connection.getresponse()
    assert response.status == 200 and b"plotly.js" in response.read(400)


def test_accepted_connections_send_without_nagle():
    """The listening socket is a TCP socket by its protocol number, so asyncio (which serves it in
    uvicorn) turns Nagle's algorithm off on every accepted connection: with it on, a response's last
    segment waited for the client's delayed ACK, about 40 ms per update on a keep-alive connection."""
    import asyncio
    import socket

    listening = listen("127.0.0.1", 0, warn=lambda message: None)

    async def accepted_nodelay() -> int:
        seen = asyncio.get_running_loop().create_future()

        class Probe(asyncio.Protocol):
            def connection_made(self, transport):
                sock = transport.get_extra_info("socket")
                seen.set_result(sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY))
                transport.close()

        server = await asyncio.get_running_loop().create_server(Probe, sock=listening.sock)
        _, writer = await asyncio.open_connection(*listening.sock.getsockname()[:2])
        value = await asyncio.wait_for(seen, 10)
        writer.close()
        server.close()
        await server.wait_closed()
        return value

    try:
        assert listening.sock.proto == socket.IPPROTO_TCP
        assert asyncio.run(accepted_nodelay()) != 0
    finally:
        listening.sock.close()


def test_server_refuses_other_paths_and_keeps_serving(server, study):
    process, url, designs = server
    for path in ("/static/../../../../etc/passwd", "/static/%2e%2e/%2e%2e/%2e%2e/etc/passwd", "/etc/passwd",
                 f"/static/{study}/gait_1.30/gait.json", "/vendor/../gait_1.30/gait.json"):
        status, answer = request(url, path)
        assert status == 404 and "root:" not in str(answer) and "walkassist gait" not in str(answer), path
    for name in ("../outside", str(study / "evil"), "/tmp/evil-explore"):
        status, answer = request(url, "/api/save", {"gait": "g0", "design": DESIGN, "name": name})
        assert status == 400 and answer["error"].startswith("name = "), answer
    for gait in ("../gait_1.30", str(study / "gait_1.30")):
        status, answer = request(url, "/api/gait", {"gait": gait})
        assert status == 400 and answer["error"].startswith("gait = ")
    assert not (study / "evil").exists() and not Path("/tmp/evil-explore").exists()
    assert not (designs.parent / "outside").exists()
    assert process.poll() is None


@pytest.mark.parametrize("payload, headers, needle", [
    (b"{not json", None, "request body"),
    (b"[1, 2]", None, "request body"),
    ({"gait": "g0"}, {"Content-Type": "text/plain"}, "Content-Type"),
    ({"design": DESIGN}, None, "request = ['design'] is invalid: a JSON object with 'gait'"),
    ({"gait": "g0", "design": {**DESIGN, "u1": 7}}, None, "u1 = 7"),
])
def test_bad_requests_get_a_message_and_the_server_keeps_serving(server, payload, headers, needle):
    process, url, _ = server
    status, answer = request(url, "/api/evaluate", payload, headers)
    assert status == 400 and needle in answer["error"], answer
    status, answer = request(url, "/api/evaluate", {"gait": "g0", "design": DESIGN})
    assert status == 200 and answer["reduction_pct"] > 0.0
    assert process.poll() is None


def test_requests_for_another_host_name_are_refused(server):
    _, url, _ = server
    status, _ = request(url, "/api/catalogue", headers={"Host": "example.com"})
    assert status == 400


@pytest.mark.slow  # a real browser or server process (tens of seconds)
def test_small_load_no_failure_and_flat_memory(server):
    """4 clients x 30 design updates (the full-size run and its latency figures: benchmarks/bench_explore.py)."""
    process, url, _ = server
    host, port = re.match(r"http://([^:/]+):(\d+)/", url).groups()

    def client(seed: int, count: int, out: list) -> None:
        rng = np.random.default_rng(seed)
        connection = http.client.HTTPConnection(host, int(port), timeout=60)
        for _ in range(count):
            row = rng.uniform([0.0, -0.05, 0.0, -0.05, -1.0, 0.0], [1.0, 0.05, 1.0, 0.05, 1.0, 20000.0])
            design = dict(zip(("u1", "v1_m", "u2", "v2_m", "d_s", "stiffness_N_per_m"), row.tolist()))
            start = time.perf_counter()
            connection.request("POST", "/api/evaluate", json.dumps({"gait": "g1", "design": design}),
                               {"Content-Type": "application/json"})
            response = connection.getresponse()
            answer = json.loads(response.read())
            out.append((response.status, time.perf_counter() - start, answer.get("reduction_pct")))
        connection.close()

    def run(count: int) -> list:
        results: list = []
        threads = [threading.Thread(target=client, args=(seed, count, results)) for seed in range(4)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        return results

    run(10)  # warm-up
    before = memory_kib(process.pid)
    results = run(30) + run(30)
    after = memory_kib(process.pid)
    latency = np.array([r[1] for r in results]) * 1000
    print(f"\n{len(results)} updates from 4 clients: median {np.median(latency):.1f} ms, "
          f"95th percentile {np.percentile(latency, 95):.1f} ms; memory {before / 1024:.1f} -> {after / 1024:.1f} MiB")
    assert [r[0] for r in results] == [200] * 240 and all(r[2] is not None for r in results)
    # flat: the server keeps nothing per request (a few MiB of allocator noise allowed)
    assert after - before < 16 * 1024


def test_host_names_and_the_warning_for_a_non_loopback_address(study, tmp_path):
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.0.2.10")
    # a documentation-range address (RFC 5737) is not this machine's: the warning, then a one-line bind error
    result = subprocess.run([sys.executable, "-m", "walkassist.cli", "explore", str(study / "gait_1.10"), "--host",
                             "192.0.2.10", "--no-browser", "--designs", str(tmp_path / "d")],
                            capture_output=True, text=True, timeout=120)
    lines = result.stderr.splitlines()
    assert result.returncode == 1 and len(lines) == 2, result.stderr
    assert lines[0].startswith("warning: --host 192.0.2.10 is not a loopback address")
    assert lines[1].startswith("error: ") and "Traceback" not in result.stderr


@pytest.mark.slow  # a real browser or server process (tens of seconds)
def test_ctrl_c_stops_the_server_with_the_cli_s_interrupt_status(study, tmp_path, interruptible):
    with explore_server(study / "gait_1.10", "--designs", tmp_path / "d", "--host", "localhost",
                        preexec_fn=interruptible) as (process, url):
        assert url.startswith("http://localhost:")
        assert request(url, "/api/catalogue")[0] == 200
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=30) == 130
        assert process.stderr.read() == "interrupted\n"


# ------------------------------------------------------------------------------ in a real browser
#: The operating system's Chromium, driven by Playwright; its switches for a quiet, offline,
#: sandbox-free headless run (a fresh profile per run).
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
TIMEOUT_MS = 90_000


@pytest.fixture(scope="module")
def served(study, server):
    process, url, designs = server
    return {"study": study, "designs": designs, "url": url, "process": process,
            "catalogue": request(url, "/api/catalogue")[1]}


@pytest.fixture(scope="module")
def browser_context():
    sync_api = pytest.importorskip("playwright.sync_api")
    if not Path(CHROMIUM).exists():
        pytest.skip("needs Debian's chromium (.ci/run installs it)")
    profile = tempfile.mkdtemp(prefix="walkassist-chromium-")
    with sync_api.sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS, accept_downloads=True,
            viewport={"width": 1500, "height": 1250})
        context.set_default_timeout(TIMEOUT_MS)
        yield context
        context.close()
    shutil.rmtree(profile, ignore_errors=True)


def open_page(context, url: str):
    page = context.new_page()
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(url)
    settle(page)
    page.errors = errors
    return page


def settle(page) -> None:
    """Wait until the page has a result for its gait and no request is in flight."""
    page.wait_for_function("window.explore && window.explore.result && window.explore.requests === 0 "
                           "&& window.explore.result.gait === window.explore.gait")


def displayed_design(page) -> Design:
    d = page.evaluate("window.explore.design")
    assert d["free_length_m"] is None
    return Design(d["u1"], d["v1_m"], d["u2"], d["v2_m"], d["d_s"], d["stiffness_N_per_m"])


def gait_of(served, source: str, speed: float) -> str:
    return next(g["id"] for g in served["catalogue"]["gaits"] if g["source"] == source and g["speed_m_s"] == speed)


def drag_handle(page, end: int, leg: str, dx: float, dy: float) -> None:
    box = page.locator(f'circle.handle[data-end="{end}"][data-leg="{leg}"]').bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for step in range(1, 6):
        page.mouse.move(x + dx * step / 5, y + dy * step / 5)
    page.mouse.up()
    settle(page)


@pytest.mark.slow  # a real browser or server process (tens of seconds)
def test_drag_switch_gait_save_and_evaluate_from_the_cli(served, browser_context, tmp_path):
    page = open_page(browser_context, served["url"])
    study = served["study"]
    predicted = gait_of(served, "predicted", 1.1)
    page.select_option("#gait-select", predicted)
    settle(page)
    for field, value in (("u1", "0.5"), ("u2", "0.7")):  # thigh to pelvis, then drag end 2 onto the trunk
        page.fill(f"#{field}", value)
        page.press(f"#{field}", "Tab")
        page.wait_for_function(f"window.explore.design.{field} === {value}")
        settle(page)
    before = page.inner_text("#reduction-a")
    design_before = displayed_design(page)
    drag_handle(page, 2, "r", 15, -45)  # end 2 of the right leg's spring (on the pelvis), up onto the trunk
    design = displayed_design(page)
    assert design.u2 > 0.8 and design_before.u2 < 0.8
    assert (design.u1, design.v1) == (design_before.u1, design_before.v1)
    shown = page.inner_text("#reduction-a")
    assert shown != before and abs(float(shown[:-2])) > 0.1  # a spring across the hip and the lumbar joint
    gait = Gait.load(study / "gait_1.10")
    expected = evaluate_design(gait, design).reduction_pct
    assert shown == f"{expected:.2f} %"
    # the same number from the batched objective, an independent implementation
    batch = BatchObjective(gait)
    f = float(batch.evaluate(design.u1, design.v1, design.u2, design.v2, design.d_s, design.stiffness)[0])
    assert f"{100 * (1 - f / batch.baseline):.2f} %" == shown
    # the same design on the normative adult: the transfer
    page.select_option("#gait-select", gait_of(served, "normative", 1.1))
    settle(page)
    assert displayed_design(page) == design
    on_normative = page.inner_text("#reduction-a")
    normative_folder = study / "normative_gaits" / "gait_1.10"
    assert on_normative == f"{evaluate_design(Gait.load(normative_folder), design).reduction_pct:.2f} %"
    page.fill("#save-name", "dragged")
    page.click("#save")
    page.wait_for_function("document.getElementById('save-result').textContent.includes('saved')")
    assert "walkassist evaluate --gait" in page.inner_text("#save-result")
    result = invoke("evaluate", "--gait", str(normative_folder), "--placement", str(served["designs"] / "dragged"))
    assert result.exit_code == 0, result.output
    from_cli = re.search(r"([-\d.]+) % less", result.stdout).group(1)
    assert f"{from_cli} %" == on_normative
    page.wait_for_timeout(300)  # let the charts finish drawing
    page.screenshot(path=str(tmp_path / "explore.png"), full_page=True)
    assert (tmp_path / "explore.png").stat().st_size > 50_000
    assert page.errors == []
    page.close()


@pytest.mark.slow  # a real browser or server process (tens of seconds)
def test_two_tabs_are_independent(served, browser_context):
    first, second = open_page(browser_context, served["url"]), open_page(browser_context, served["url"])
    reduction, design = second.inner_text("#reduction-a"), second.evaluate("window.explore.design")
    first.fill("#u1", "0.45")
    first.press("#u1", "Tab")
    first.wait_for_function("window.explore.design.u1 === 0.45")
    settle(first)
    assert first.inner_text("#reduction-a") != reduction
    first.select_option("#gait-select", gait_of(served, "normative", 1.3))
    settle(first)
    second.wait_for_timeout(500)
    assert second.evaluate("window.explore.design") == design and second.inner_text("#reduction-a") == reduction
    assert second.evaluate("window.explore.gait") == served["catalogue"]["start_gait"]
    first.close()
    second.close()


@pytest.mark.slow  # a real browser or server process (tens of seconds)
def test_a_bad_value_shows_the_message_and_the_page_goes_on(served, browser_context):
    page = open_page(browser_context, served["url"])
    reduction = page.inner_text("#reduction-a")
    page.fill("#u1", "1.5")
    page.press("#u1", "Tab")
    page.wait_for_function("document.getElementById('message').className === 'error'")
    assert page.inner_text("#message") == "u1 = 1.5 is invalid: a finite number in [0.0, 1.0]"
    assert page.inner_text("#reduction-a") == reduction  # the last valid design stays shown
    page.fill("#v2", "2.5")
    page.press("#v2", "Tab")
    page.wait_for_function("window.explore.design.v2_m === 0.025")
    settle(page)
    assert page.inner_text("#message") == ""
    assert served["process"].poll() is None
    page.close()


@pytest.mark.slow  # a real browser or server process (tens of seconds)
def test_a_landscape_click_moves_the_design_to_the_cell(served, browser_context):
    page = open_page(browser_context, served["url"])
    page.select_option("#gait-select", gait_of(served, "predicted", 1.3))
    page.wait_for_function("window.explore.landscape && window.explore.landscape.gait === window.explore.gait")
    settle(page)
    land = page.evaluate("window.explore.landscape")
    grid = np.array(land["reduction_pct"], dtype=float)
    i, j = np.unravel_index(np.nanargmax(grid), grid.shape)
    edges = land["edges"]
    u1, u2 = 0.5 * (edges[i] + edges[i + 1]), 0.5 * (edges[j] + edges[j + 1])
    box = page.locator("#chart-landscape .nsewdrag").first.bounding_box()
    page.mouse.click(box["x"] + u1 * box["width"], box["y"] + (1.0 - u2) * box["height"])
    page.wait_for_function(f"window.explore.design.u1 === {land['u1'][i][j]!r}")
    settle(page)
    design = page.evaluate("window.explore.design")
    assert [design[k] for k in ("u1", "v1_m", "u2", "v2_m", "d_s")] == [land[k][i][j] for k in
                                                                       ("u1", "v1_m", "u2", "v2_m", "d_s")]
    assert page.inner_text("#reduction-a") == f"{grid[i, j]:.2f} %"
    page.close()


@pytest.mark.slow  # a real browser or server process (tens of seconds)
def test_compare_pins_a_design_and_figures_export_as_png_and_svg(served, browser_context):
    page = open_page(browser_context, served["url"])
    pinned = page.inner_text("#reduction-a")
    page.click("#pin")
    page.wait_for_function("window.explore.pinnedResult !== null")
    settle(page)
    page.fill("#k", "12")
    page.press("#k", "Tab")
    page.wait_for_function("window.explore.design.stiffness_N_per_m === 12000")
    settle(page)
    assert page.inner_text("#reduction-b") == pinned != page.inner_text("#reduction-a")
    assert page.locator("#chart-power .trace.bars").count() == 3  # without, A, B
    for target, fmt, magic in (("body", "svg", b"<svg"), ("body", "png", b"\x89PNG"),
                               ("chart-moments", "svg", b"<svg"), ("chart-landscape", "png", b"\x89PNG")):
        with page.expect_download() as download:
            page.click(f'[data-export="{target}"][data-format="{fmt}"]')
        path = download.value.path()
        content = Path(path).read_bytes()
        assert content.startswith(magic) and len(content) > 2_000, (target, fmt, content[:40])
        assert download.value.suggested_filename.endswith(f".{fmt}")
    page.close()
