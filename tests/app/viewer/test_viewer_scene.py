"""The 3D view without a browser: scene geometry, material flights, the viewer server and its route."""

from __future__ import annotations

import math
import socket
import time
import urllib.request

import numpy as np
import pytest

from flipflow.core.impact import flight_time, launch
from flipflow.core.scenario import resolve
from flipflow.core.si import G_M_S2

import flipflow.app.viewer.viewer  # noqa: F401  (installs its warning filter outside pytest's per-test capture)
from flipflow.app.viewer import scene as scene3d
from flipflow.app.api.service import compute_operating_point
from flipflow.app.viewer.scene import PANEL_SEGMENTS, SPRING_SEGMENTS_PER_COIL, MachineLayout
from flipflow.app.viewer.scene_motion import Particles, build_scene_data
from tests.support.waiting import wait_until

PRESETS = ("paper-calibrated", "paper-printed")

MACHINE_NODES = {
    "/ground", "/ground/pedestals", "/main", "/main/structure", "/floating", "/floating/structure",
    "/springs/isolation", "/springs/rubber", "/deck/panels", "/deck/panel_edges",
    "/labels/feed", "/labels/discharge",
} | {f"/main/exciter_{i}{s}" for i in (0, 1) for s in ("", "/housing", "/rotor", "/rotor/arm", "/rotor/mass")}
MATERIAL_NODES = {"/material/particles", "/material/trajectories"}


@pytest.fixture(scope="module", params=PRESETS)
def scene(request):
    return build_scene_data(compute_operating_point(resolve(request.param)), request.param)


CUSTOM = {"arc_radius_m": 3.0, "arc_angle_deg": 30.0, "centroid_radius_m": 3.2, "centroid_angle_deg": 15.0,
          "l2_m": 1.9, "gamma_deg": 15.0}  # far from the presets: short tight arc, springs beyond the deck


@pytest.fixture(scope="module", params=PRESETS + ("custom",))
def any_scene(request):
    if request.param == "custom":
        return build_scene_data(compute_operating_point(resolve(None, CUSTOM)), "paper-calibrated")
    return build_scene_data(compute_operating_point(resolve(request.param)), request.param)


# --- dimensions ---------------------------------------------------------------------

def test_dimensions_follow_R_delta_l2(any_scene):
    sd = any_scene
    m, L = sd.model.machine, sd.layout
    d = L.dims
    assert d.arc_length == pytest.approx(m.R * m.delta)
    assert d.n_panels % 2 == 0 and 4 <= d.n_panels <= 40
    assert d.n_panels * d.panel_arc == pytest.approx(m.R * m.delta)
    assert d.n_panels == min(40, max(4, 2 * round(m.R * m.delta / 0.7)))
    assert d.width == pytest.approx(0.45 * m.R * m.delta)
    np.testing.assert_allclose(L.spring_x, [-m.l2, m.l2])
    # the deck: radius R about the arc centre, angle δ, tangent to the horizontal at the discharge end
    alpha = np.linspace(0, m.delta, 50)
    p = L.deck_point(alpha)
    np.testing.assert_allclose(np.linalg.norm(p - L.center, axis=1), m.R, rtol=1e-12)
    np.testing.assert_allclose(L.deck_tangent(0.0), [1.0, 0.0], atol=1e-15)
    assert np.argmin(p[:, 1]) == 0  # the discharge end is the lowest point
    ends = L.deck_point(np.array([0.0, m.delta])) - L.center
    angle = math.acos(np.dot(ends[0], ends[1]) / m.R ** 2)
    assert angle == pytest.approx(m.delta)
    # the centroid (world origin) lies at R1, σ1 from the arc centre, as eq 34 places it
    assert np.linalg.norm(L.center) == pytest.approx(m.R1)
    # beams alternate main / floating, both ends on the main frame
    assert L.beam_alpha.shape == (d.n_panels + 1,)
    assert not L.beam_on_floating[0] and not L.beam_on_floating[-1]
    assert np.all(L.beam_on_floating[1:] != L.beam_on_floating[:-1])
    # the exciter force line passes at l1 from the centroid, on the side that gives -P·l1 (eq 18)
    e = L.exciter_center
    moment_arm = e[0] * L.e_dir[1] - e[1] * L.e_dir[0]
    assert moment_arm == pytest.approx(-m.l1, abs=1e-12)
    # screen axes (MODEL.md s.1)
    np.testing.assert_allclose(L.ex, [math.cos(m.gamma), -math.sin(m.gamma)])
    np.testing.assert_allclose(L.ey, [math.sin(m.gamma), math.cos(m.gamma)])


def test_node_names_and_counts(scene):
    L = scene.layout
    d = L.dims
    specs = {s.name: s for s in L.node_specs()}
    assert set(specs) == MACHINE_NODES
    n_float = int(L.beam_on_floating.sum())
    assert n_float == d.n_panels // 2
    assert specs["/springs/isolation"].props["points"].shape == (
        4 * d.spring_coils * SPRING_SEGMENTS_PER_COIL, 2, 3)
    assert L.n_isolation == 4 and L.n_rubber == 2 * n_float
    assert specs["/springs/rubber"].props["points"].shape == (5 * L.n_rubber, 2, 3)
    assert specs["/deck/panels"].props["vertices"].shape == (d.n_panels * (PANEL_SEGMENTS + 1) * 2, 3)
    assert specs["/deck/panels"].props["faces"].shape == (d.n_panels * PANEL_SEGMENTS * 2, 3)
    assert specs["/deck/panels"].props["faces"].max() < specs["/deck/panels"].props["vertices"].shape[0]
    assert specs["/deck/panel_edges"].props["points"].shape == (2 * d.n_panels * PANEL_SEGMENTS, 2, 3)
    dynamic = {n for n, s in specs.items() if s.dynamic}
    assert dynamic == {"/main", "/floating", "/main/exciter_0/rotor", "/main/exciter_1/rotor",
                       "/springs/isolation", "/springs/rubber", "/deck/panels", "/deck/panel_edges"}
    # isolation springs stand on the ground at x = ±l2 and end at the main frame's brackets
    iso = specs["/springs/isolation"].props["points"]
    n_per = d.spring_coils * SPRING_SEGMENTS_PER_COIL
    for i, (x, w) in enumerate((x, w) for x in L.spring_x for w in L.spring_lateral):
        spring = iso[i * n_per:(i + 1) * n_per]
        np.testing.assert_allclose(spring[0, 0], [x, w, L.ground_z], atol=1e-12)
        np.testing.assert_allclose(spring[-1, 1], [x, w, L.bracket_z], atol=1e-12)
        height = spring[-1, 1, 2] - spring[0, 0, 2]
        assert height == pytest.approx(d.spring_height)


def test_frames_move_with_q(scene):
    L = scene.layout
    k = 7.0
    lengths = L.panel_lengths(np.zeros((5, 1)), k)
    x1, y1, x2, y2 = 1e-3, -2e-3, 3e-3, 4e-4
    fs = L.frame(np.array([x1, y1, x2, y2, 0.0]), k, 0.0, lengths)
    main_d = k * (x1 * L.ex + y1 * L.ey)
    flt_d = k * ((x1 + x2) * L.ex + (y1 + y2) * L.ey)
    np.testing.assert_allclose(fs.poses["/main"][0], [main_d[0], 0, main_d[1]], atol=1e-15)
    np.testing.assert_allclose(fs.poses["/floating"][0], [flt_d[0], 0, flt_d[1]], atol=1e-15)
    # rubber blocks: the floating edge is displaced by k·(x2, y2) relative to the main edge
    rest = L.frame(np.zeros(5), k, 0.0, lengths).points["/springs/rubber"]
    moved = fs.points["/springs/rubber"]
    rel = (moved - rest).reshape(-1, 5, 2, 3)
    np.testing.assert_allclose(rel[:, 0][..., [0, 2]].reshape(-1, 2), np.tile(flt_d, (2 * rel.shape[0], 1)),
                               atol=1e-12)  # floating edge
    np.testing.assert_allclose(rel[:, 1][..., [0, 2]].reshape(-1, 2), np.tile(main_d, (2 * rel.shape[0], 1)),
                               atol=1e-12)  # main edge
    # isolation springs stretch: bottoms fixed, tops follow the main frame
    iso_rest = L.frame(np.zeros(5), k, 0.0, lengths).points["/springs/isolation"]
    iso = fs.points["/springs/isolation"]
    np.testing.assert_allclose(iso[0, 0], iso_rest[0, 0])
    n_per = L.dims.spring_coils * SPRING_SEGMENTS_PER_COIL
    np.testing.assert_allclose(iso[n_per - 1, 1] - iso_rest[n_per - 1, 1], [main_d[0], 0, main_d[1]], atol=1e-12)
    # φ > 0 turns the body counter-clockwise in the (x, up) plane: world +X towards +Z
    phi = 0.01
    w = L.frame(np.array([0, 0, 0, 0, phi]), 1.0, 0.0, lengths).poses["/main"][1]
    R = _quat_matrix(w)
    np.testing.assert_allclose(R @ [1, 0, 0], [math.cos(phi), 0, math.sin(phi)], atol=1e-12)


def _quat_matrix(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def test_rotors_counter_rotate_and_sum_along_the_force(scene):
    L = scene.layout
    w = scene.omega
    for t in np.linspace(0, scene.period, 7):
        a = L.rotor_angles(w, t)
        total = np.array([np.cos(a).sum(), np.sin(a).sum()]) / 2  # unit unbalance force per rotor, mean
        np.testing.assert_allclose(total, math.sin(w * t) * L.e_dir, atol=1e-12)
    da = L.rotor_angles(w, 1e-4) - L.rotor_angles(w, 0.0)
    assert da[0] > 0 > da[1]


def test_panels_flex_with_the_relative_motion(scene):
    """Eq 23's sag from the actual shortening; neighbouring panels flex in antiphase."""
    L = scene.layout
    k = 10.0
    e = 2e-3
    states = np.array([[0, 0, s, 0, 0] for s in (-e, e)]).T
    lengths = L.panel_lengths(states, k)
    pts, h = L.panel_shape(np.array([0, 0, e, 0, 0]), k, lengths)
    # x2 > 0 moves floating beams towards the discharge end: panel 0 (main -> floating) closes
    assert h[0] > 0 and h[1] == 0
    assert np.all(h[0::2] > 0) and np.all(h[1::2] == 0)
    ends, _ = L.panel_ends(np.array([0, 0, e, 0, 0]), k)
    c = np.linalg.norm(ends[1:] - ends[:-1], axis=1)
    np.testing.assert_allclose(h, np.sqrt(4 * lengths * np.maximum(lengths - c, 0)) / np.pi)
    # the sag is a half sine through both beam points, away from the arc centre
    np.testing.assert_allclose(pts[:, 0], ends[:-1], atol=1e-12)
    np.testing.assert_allclose(pts[:, -1], ends[1:], atol=1e-12)
    mid = pts[0, PANEL_SEGMENTS // 2]
    chord_mid = 0.5 * (ends[0] + ends[1])
    assert np.linalg.norm(mid - chord_mid) == pytest.approx(h[0])
    assert np.linalg.norm(mid - L.center) > np.linalg.norm(chord_mid - L.center)
    # the drawn panel keeps its length (inextensible, to the small-sag order of eq 23)
    arc = np.linalg.norm(np.diff(pts[0], axis=0), axis=1).sum()
    assert arc == pytest.approx(lengths[0], rel=2e-2)
    # y2 flexes the panels too
    _, hy = L.panel_shape(np.array([0, 0, 0, e, 0]), k, L.panel_lengths(
        np.array([[0, 0, 0, s, 0] for s in (-e, e)]).T, k))
    assert np.any(hy > 0)


# --- material ---------------------------------------------------------------------

def test_particles_follow_the_impact_model(scene):
    imp = scene.steady.impact
    inp = imp.inputs
    p = scene.particles(250)
    assert p.count == 250
    T = 2 * math.pi / inp.omega
    assert np.all((p.alpha > 0) & (p.alpha < inp.delta))
    assert np.all((p.tau >= 0) & (p.tau < T))
    L = launch(p.tau, inp)
    np.testing.assert_array_equal(p.v0, L.v0)
    np.testing.assert_array_equal(p.theta, L.theta)
    # flight time is core's eq 28, positive exactly where the element flies
    np.testing.assert_array_equal(p.t2, flight_time(p.alpha, p.v0, p.theta))
    assert np.all(p.t2 > 0)
    assert np.all((p.alpha + p.theta > 0) & (p.alpha + p.theta < math.pi))
    # launch on the response's clock: τ = t + ψ/ω (MODEL.md s.0 item 4)
    np.testing.assert_allclose(np.mod(p.t_launch + imp.psi / inp.omega - p.tau + T / 2, T) - T / 2, 0, atol=1e-12)
    # launch point on the deck, landing on the tangent plane of the launch point
    layout = scene.layout
    np.testing.assert_allclose(p.start, layout.deck_point(p.alpha))
    n = layout.deck_normal(p.alpha)
    t = layout.deck_tangent(p.alpha)
    normal_offset = np.einsum("ij,ij->i", p.landing - p.start, n)
    np.testing.assert_allclose(normal_offset, 0.0, atol=1e-12)
    np.testing.assert_allclose(p.position_2d(p.t2), p.landing, atol=1e-15)
    # mid-flight the particle is above that plane; it lands downstream of where it would on a flat floor
    mid = np.einsum("ij,ij->i", p.position_2d(p.t2 / 2) - p.start, n)
    assert np.all(mid > 0)
    along = np.einsum("ij,ij->i", p.landing - p.start, t)
    expected = p.v0 * np.cos(p.alpha + p.theta) * p.t2 + 0.5 * G_M_S2 * np.sin(p.alpha) * p.t2 ** 2
    np.testing.assert_allclose(along, expected, rtol=1e-9, atol=1e-12)  # eq 28's c
    # the animation: in flight on the parabola, at rest on the landing point afterwards
    j = int(np.argmax(p.t2))
    t_mid = p.t_launch[j] + 0.5 * p.t2[j]
    w = p.positions(t_mid)[j]
    np.testing.assert_allclose(w[[0, 2]], p.position_2d(np.full(p.count, 0.5 * p.t2[j]))[j], atol=1e-9)
    assert w[1] == p.lateral[j]
    assert np.all(p.cycle >= p.t2) and np.all(np.isclose(np.mod(p.cycle / T + 0.5, 1.0), 0.5))
    traj = p.trajectories(10)
    assert traj.shape == (250 * 10, 2, 3)


def test_particle_flight_of_the_worked_sample():
    """MODEL.md's worked sample: v0 = 0.811017, θ = 1.15916 at τ = 0 lands after t2(π/6) = 0.189728 s."""
    L = MachineLayout(build_scene_data(compute_operating_point(resolve("paper-calibrated")), "paper-calibrated").model.machine)
    alpha = np.array([0.5236])
    v0, theta = np.array([0.811017]), np.array([1.15916])
    t2 = flight_time(alpha, v0, theta)
    assert t2[0] == pytest.approx(0.189728, abs=2e-6)
    p = Particles(alpha, np.zeros(1), np.zeros(1), np.zeros(1), v0, theta, t2, L.deck_point(alpha),
                          np.zeros((1, 2)), np.ones(1), 1.0, 1)
    end = p.position_2d(t2)
    assert np.dot(end[0] - L.deck_point(alpha)[0], L.deck_normal(alpha)[0]) == pytest.approx(0.0, abs=1e-12)


def test_particles_prefix_stable_and_count_adjustable(scene):
    a = scene.particles(40)
    b = scene.particles(120)
    np.testing.assert_array_equal(a.alpha, b.alpha[:40])
    np.testing.assert_array_equal(a.tau, b.tau[:40])
    assert scene.particles(0).count == 0
    assert scene.particles(0).positions(0.1).shape == (0, 3)


# --- playback tracks -----------------------------------------------------------------

def test_tracks_reproduce_the_steady_state(scene):
    for with_impact in (True, False):
        tr = scene.track(with_impact)
        resp = scene.response(with_impact)
        ts = np.linspace(0, 3 * scene.period, 13) + 1e-4
        direct = resp.at(ts)
        got = np.stack([tr.at(t) for t in ts], axis=1)
        scale = np.abs(direct).max(axis=1, keepdims=True)
        assert np.all(np.abs(got - direct) <= 2e-3 * scale + 1e-12)


def test_transient_track_starts_from_rest(scene):
    tr = scene.transient(True, 0.5, 64)
    assert tr.period is None and tr.duration == pytest.approx(0.5, abs=scene.period / 64)
    np.testing.assert_allclose(tr.at(0.0), 0.0, atol=1e-12)
    assert np.abs(tr.q).max() > 0


def test_auto_exaggeration(scene):
    L = scene.layout
    q = np.concatenate([scene.track(True).q, scene.track(False).q], axis=1)
    k = scene.auto_exaggeration
    assert 1 <= k <= 1000
    drawn = k * L.max_excursion(q)
    assert drawn <= scene3d.AUTO_EXCURSION * L.dims.arc_length * (1 + 1e-9) or k == 1
    # rounded down to 1, 2, 5 x 10^n: the largest drawn motion is a few percent of the deck (2.4-6 %)
    assert drawn >= scene3d.AUTO_EXCURSION / 2.5 * L.dims.arc_length
    summary = scene.summary()
    assert summary["dimensions"]["n_panels"] == L.dims.n_panels
    assert summary["amplitude"]["without_impact"]["x1_mm"] == pytest.approx(2.30, rel=1e-3)


# --- the viewer server ----------------------------------------------------------------

@pytest.fixture(scope="module")
def viewer():
    from flipflow.app.viewer.viewer import Viewer

    v = Viewer("127.0.0.1", 0)
    v.start()
    yield v
    v.stop()


def test_viewer_port_zero_info_and_http(viewer):
    info = viewer.info()
    port = viewer.port
    assert info["enabled"] is True and info["running"] is True
    assert isinstance(port, int) and port > 0
    assert viewer.origin() == f"http://127.0.0.1:{port}"  # viser's own server: loopback
    assert info["url"] == f"/viewer/page/{info['token']}"  # the page, on the main port (root-relative)
    assert info["url_template"].replace("{token}", info["token"]) == info["url"]
    assert info["token"] != viewer.info()["token"]
    import json
    json.dumps(info)
    with urllib.request.urlopen(viewer.origin() + "/", timeout=10) as r:  # viser serves its client
        assert r.status == 200
        body = r.read()
    assert b"<html" in body.lower() or b"<!doctype html" in body.lower()


def test_viewer_stop_frees_the_port():
    from flipflow.app.viewer.viewer import Viewer

    v = Viewer("127.0.0.1", 0)
    v.start()
    port = v.port
    with urllib.request.urlopen(v.origin() + "/", timeout=10) as r:
        assert r.status == 200
    v.stop()
    assert not v.running
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 0)
        s.bind(("127.0.0.1", port))  # free again
    with pytest.raises(OSError):
        urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2)


def _wait(pred, timeout=15.0):
    return wait_until(pred, timeout=timeout)


def test_headless_client_gets_its_token_scene(viewer):
    """A websocket client on /page/<token> gets a per-client scene of the token's scenario, and a
    later scenario change for the token rebuilds that client's nodes."""
    from tests.support.viewer_client import HeadlessClient

    token = "pagetoken-" + "a" * 12
    viewer.set_scene(token, "paper-printed", {"speed_rpm": 800.0})
    ws = viewer.socket_url(f"/page/{token}")
    with HeadlessClient(ws) as client:
        s = _wait(lambda: [s for s in viewer.sessions() if s["token"] == token and s["revision"]])[0]
        assert set(s["nodes"]) == MACHINE_NODES | MATERIAL_NODES
        assert s["preset"] == "paper-printed"
        session = viewer.session(s["client_id"])
        before = session.handles["/main/structure"].points.copy()
        frames = _wait(lambda: viewer.session(s["client_id"]).frames_sent >= 10 and
                       viewer.session(s["client_id"]).frames_sent)
        assert frames >= 10 and client.messages > 0
        # the nodes are client-scoped: not in the shared scene
        assert "/main/structure" not in viewer._server.scene._handle_from_node_name
        out = viewer.set_scene(token, "paper-printed", {"arc_radius_m": 12.0}, exaggeration=30, with_impact=False)
        assert out["clients"] == 1
        session = viewer.session(s["client_id"])
        assert session.scene.revision == out["revision"]
        assert session.exaggeration == 30 and session.with_impact is False
        after = session.handles["/main/structure"].points
        assert after.shape != before.shape or not np.allclose(after, before)
        assert session.gui["exaggeration"].value == 30
        # a page with another token is untouched
        other = "othertoken-1234"
        with HeadlessClient(viewer.socket_url(f"/page/{other}")):
            o = _wait(lambda: [x for x in viewer.sessions() if x["token"] == other and x["revision"] is not None
                               or x["token"] == other and x["preset"]])[0]
            assert o["preset"] == "paper-calibrated"  # the default scene
    _wait(lambda: not [x for x in viewer.sessions() if x["token"] in (token, other)])


def test_gui_controls_drive_the_session(viewer):
    from tests.support.viewer_client import HeadlessClient

    token = "guicontrols-123"
    with HeadlessClient(viewer.socket_url(f"/page/{token}")):
        s = _wait(lambda: [x for x in viewer.sessions() if x["token"] == token and x["preset"]])[0]
        session = viewer.session(s["client_id"])
        g = session.gui
        g["particles"].value = 60
        assert session.particles.count == 60
        assert session.handles["/material/trajectories"].points.shape[0] == 60 * scene3d.TRAJECTORY_SEGMENTS
        g["play"].value = False
        t, ticks = session.t, viewer.ticks_total
        _wait(lambda: viewer.ticks_total >= ticks + 5)  # five animation ticks, each of which would advance t
        assert session.t == t
        g["play"].value = True
        _wait(lambda: session.t > t)
        g["speed"].value = 0.5
        assert session.speed == 0.5
        g["with_impact"].value = False
        assert session.with_impact is False
        session.start_transient(0.5)
        assert session.transient is not None
        assert session.info()["transient"] is True


def test_gui_changes_are_the_tokens_settings(viewer):
    """What the page's GUI changes (values over its websocket) is what GET /api/viewer/scene/{token} reports
    as the page's settings (the dashboard keeps them in its links); settings given with a scene reach the GUI."""
    from tests.support.viewer_client import HeadlessClient

    token = "guisettings-123"
    viewer.set_scene(token, None, {}, particles=500)
    with HeadlessClient(viewer.socket_url(f"/page/{token}")) as client:
        s = _wait(lambda: [x for x in viewer.sessions() if x["token"] == token and x["preset"]])[0]
        session = viewer.session(s["client_id"])
        g = session.gui
        assert session.n_particles == 500 and g["particles"].value == 500
        assert viewer.scene_state(token)["settings"] == {"particles": 500}
        for name, value in (("exaggeration", 20.0), ("particles", 800), ("trajectories", False), ("speed", 0.25)):
            t0 = g[name].update_timestamp
            client.send_gui_value(g[name], value)
            _wait(lambda: g[name].update_timestamp > t0 and g[name].value == value)
        want = {"exaggeration": 20.0, "particles": 800, "trajectories": False, "playback_speed": 0.25}
        _wait(lambda: viewer.scene_state(token)["settings"] == want)
        # a new scenario for the token (a solve) leaves the GUI's choices alone
        viewer.set_scene(token, None, {"speed_rpm": 700.0})
        assert session.settings() == want and g["particles"].value == 800
        viewer.set_scene(token, None, {}, exaggeration=7, with_impact=False)
        assert session.settings() == {**want, "exaggeration": 7, "with_impact": False}
        assert g["exaggeration"].value == 7 and g["with_impact"].value is False


def test_set_scene_validation(viewer):
    from pydantic import ValidationError

    with pytest.raises(ValueError):
        viewer.set_scene("bad token!", None, {})
    with pytest.raises(ValidationError):
        viewer.set_scene("validtoken-1", None, {"arc_radius_m": -1.0})
    out = viewer.set_scene("validtoken-1", None, {})
    assert viewer.scene_state("validtoken-1")["revision"] == out["revision"]
    assert viewer.scene_state("neverseen-123") is None


def test_route(tmp_path):
    from fastapi.testclient import TestClient
    from flipflow.app.viewer.session import EXAGGERATION_RANGE, MAX_PARTICLES, SPEED_RANGE, TRANSIENT_RANGE_S

    from flipflow.app.web.main import create_app
    from flipflow.app.api.settings import Settings
    from flipflow.app.web.routes.viewer import viewer_router

    app = create_app(Settings(data_dir=tmp_path, viewer_port=0))
    if not any(getattr(r, "path", None) == "/api/viewer/scene" for r in app.routes):
        app.include_router(viewer_router(app.state.viewer))
    with TestClient(app, base_url="http://127.0.0.1") as http:
        info = http.get("/api/viewer").json()
        assert info["enabled"] and info["url"] == f"/viewer/page/{info['token']}"
        token = info["token"]
        r = http.post("/api/viewer/scene", json={"token": token, "preset": "paper-printed",
                                                 "params": {"speed_rpm": 700.0}, "exaggeration": 12})
        assert r.status_code == 200, r.text
        body = r.json()
        assert body["token"] == token and body["summary"]["speed_rpm"] == 700.0
        state = http.get(f"/api/viewer/scene/{token}").json()
        assert state["revision"] == body["revision"] and state["exaggeration"] == 12
        # the view settings are kept for the token: a later scenario (a solve) without them keeps them
        r = http.post("/api/viewer/scene", json={"token": token, "particles": 800, "trajectories": False,
                                                 "playback_speed": 0.5, "transient_duration_s": 2.0})
        assert r.status_code == 200, r.text
        http.post("/api/viewer/scene", json={"token": token, "params": {"speed_rpm": 720.0}})
        state = http.get(f"/api/viewer/scene/{token}").json()
        assert state["settings"] == {"exaggeration": 12, "particles": 800, "trajectories": False,
                                     "playback_speed": 0.5, "transient_duration_s": 2.0}
        # bounds: the ones the viewer's own controls have (one place: app.viewer.session)
        for name, bad in (("particles", MAX_PARTICLES + 1), ("particles", -1), ("playback_speed", SPEED_RANGE[1] * 2),
                          ("exaggeration", EXAGGERATION_RANGE[0] / 2), ("transient_duration_s", TRANSIENT_RANGE_S[1] + 1)):
            r = http.post("/api/viewer/scene", json={"token": token, name: bad})
            assert r.status_code == 422 and r.json()["detail"][0]["field"] == name, (name, r.text)
        doc = http.get("/api/schema").json()["requests"]["viewer_scene"]
        assert doc["particles"]["max"] == MAX_PARTICLES and doc["playback_speed"]["min"] == SPEED_RANGE[0]
        bad = http.post("/api/viewer/scene", json={"token": token, "params": {"arc_angle_deg": 200.0}})
        assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "arc_angle_deg"
        assert http.post("/api/viewer/scene", json={"token": "no", "params": {}}).status_code == 422
        assert http.post("/api/viewer/scene", json={"token": token, "preset": "nope"}).status_code == 422
        assert http.get("/api/viewer/scene/unknowntoken-1").status_code == 404
        csp = http.get("/api/viewer").headers["content-security-policy"]
        assert "frame-src 'self';" in csp and "connect-src 'self';" in csp  # the viewer is same-origin


# --- GUI values are checked on the server ------------------------------------------------

def test_bounded():
    from flipflow.app.viewer.session import _bounded

    assert _bounded(0.5, 0.0, 1.0, 0.25) == 0.5
    assert _bounded(7, 0.0, 1.0, 0.25) == 1.0 and _bounded(-7.0, 0.0, 1.0, 0.25) == 0.0
    for bad in (math.nan, math.inf, -math.inf, float("nan"), "x", None, 10 ** 400):
        assert _bounded(bad, 0.0, 1.0, 0.25) == 0.25
    assert _bounded("0.75", 0.0, 1.0, 0.25) == 0.75  # viser only type-converts, so accept what float() does


BAD_FLOATS = (math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, -5.0, 1e9)


def _assert_session_bounded(session):
    from flipflow.app.viewer.session import EXAGGERATION_RANGE, MAX_PARTICLES, SPEED_RANGE, TRANSIENT_RANGE_S

    assert math.isfinite(session.speed) and SPEED_RANGE[0] <= session.speed <= SPEED_RANGE[1]
    assert math.isfinite(session.exaggeration)
    assert EXAGGERATION_RANGE[0] <= session.exaggeration <= EXAGGERATION_RANGE[1]
    assert math.isfinite(session.transient_s) and TRANSIENT_RANGE_S[0] <= session.transient_s <= TRANSIENT_RANGE_S[1]
    assert isinstance(session.n_particles, int) and 0 <= session.n_particles <= MAX_PARTICLES
    assert session.particles is None or session.particles.count <= session.n_particles
    assert np.all(np.isfinite(session.lengths))
    if session.transient is not None:
        assert session.transient.duration <= TRANSIENT_RANGE_S[1] + session.scene.period


def test_gui_values_are_clipped_and_non_finite_ignored(viewer):
    """The callbacks the GUI fires (here through the handles' server-side setters, which run the same
    callbacks) keep every value finite and inside the control's range; the GUI shows the value in use."""
    from tests.support.viewer_client import HeadlessClient
    from flipflow.app.viewer.session import MAX_PARTICLES

    token = "guibounds-1234"
    with HeadlessClient(viewer.socket_url(f"/page/{token}")):
        s = _wait(lambda: [x for x in viewer.sessions() if x["token"] == token and x["preset"]])[0]
        session = viewer.session(s["client_id"])
        g = session.gui
        g["speed"].value = 0.4
        g["exaggeration"].value = 25.0
        g["duration"].value = 1.5
        for bad in BAD_FLOATS:
            before = (session.speed, session.exaggeration, session.transient_s)
            g["speed"].value = bad
            g["exaggeration"].value = bad
            g["duration"].value = bad
            _assert_session_bounded(session)
            if not math.isfinite(bad):  # ignored: the previous value stays, on the GUI too
                assert (session.speed, session.exaggeration, session.transient_s) == before
            assert g["speed"].value == session.speed and g["exaggeration"].value == session.exaggeration
            assert g["duration"].value == session.transient_s
        g["speed"].value = 1e9
        assert session.speed == 1.0
        g["exaggeration"].value = -1e9
        assert session.exaggeration == 1.0
        g["duration"].value = 1e9
        assert session.transient_s == 30.0
        for bad in (10 ** 9, -10 ** 9, MAX_PARTICLES + 1, -1):
            g["particles"].value = bad
            _assert_session_bounded(session)
            assert g["particles"].value == session.n_particles
        assert session.n_particles == 0
        g["particles"].value = 10 ** 9
        assert session.n_particles == MAX_PARTICLES and session.particles.count <= MAX_PARTICLES
        # the same methods the callbacks call, with what no GUI handle would hold
        for bad in (math.nan, math.inf, -math.inf, "nan", None):
            n, k, v, d = session.n_particles, session.exaggeration, session.speed, session.transient_s
            assert session.set_particle_count(bad) == n
            session.set_exaggeration(bad, update_gui=True)
            assert session.exaggeration == k and g["exaggeration"].value == k
            assert session.set_speed(bad) == v and session.set_transient_duration(bad) == d
            _assert_session_bounded(session)
        # the transient button: its duration clipped to the number box's range
        session.set_transient_duration(0.5)
        session.start_transient(math.nan)
        assert session.transient is not None
        assert session.transient.duration == pytest.approx(0.5, abs=session.scene.period / 64)
        session.start_transient(1e9)
        assert session.transient_s == 30.0
        assert session.transient.duration == pytest.approx(30.0, abs=session.scene.period)
        session.start_transient(-math.inf)
        assert session.transient.duration == pytest.approx(30.0, abs=session.scene.period)
        session.start_transient(0.0)
        assert session.transient_s == 0.2
        _assert_session_bounded(session)
        assert session.tick(time.perf_counter()) and session.tick(time.perf_counter() + 0.1)
        assert math.isfinite(session.t)


def test_gui_values_from_the_websocket_are_checked(viewer):
    """Values sent over the page's websocket, as a browser GUI (or anything else) would send them,
    reach the server with only viser's type conversion; the session still clips them and ignores
    non-finite ones, and shows the value in use on the page's GUI."""
    from tests.support.viewer_client import HeadlessClient
    from flipflow.app.viewer.session import MAX_PARTICLES

    token = "guiwebsocket-12"
    with HeadlessClient(viewer.socket_url(f"/page/{token}")) as client:
        s = _wait(lambda: [x for x in viewer.sessions() if x["token"] == token and x["preset"]])[0]
        session = viewer.session(s["client_id"])
        g = session.gui

        def send(name, value, expected, attr):
            handle = g[name]
            t0 = handle.update_timestamp
            client.send_gui_value(handle, value)
            # viser stores the raw value first, then runs the callback, which sets the session and writes
            # the value in use back: wait for both
            _wait(lambda: handle.update_timestamp > t0 and handle.value == expected and getattr(session, attr) == expected)

        send("speed", 0.3, 0.3, "speed")
        for bad, expected in ((math.nan, 0.3), (math.inf, 0.3), (-math.inf, 0.3), (50.0, 1.0), (-1.0, 0.01)):
            send("speed", bad, expected, "speed")
            assert session.speed == expected
            _assert_session_bounded(session)
        k = session.exaggeration
        for bad, expected in ((math.nan, k), (math.inf, k), (1e12, 1000.0), (-math.inf, 1000.0), (0.0, 1.0)):
            send("exaggeration", bad, expected, "exaggeration")
            assert session.exaggeration == expected
            _assert_session_bounded(session)
        for bad, expected in ((math.nan, 3.0), (1e12, 30.0), (math.inf, 30.0), (0.0, 0.2)):
            send("duration", bad, expected, "transient_s")
            assert session.transient_s == expected
            _assert_session_bounded(session)
        for bad, expected in ((10 ** 12, MAX_PARTICLES), (-5, 0), (120, 120)):
            send("particles", bad, expected, "n_particles")
            assert session.n_particles == expected
            _assert_session_bounded(session)
        assert session.particles.count <= 120
        frames = session.frames_sent
        _wait(lambda: session.frames_sent > frames + 3)
        assert math.isfinite(session.t)
        assert client.error is None


def test_scene_route_passes_the_heavy_gate(viewer):
    """POST /api/viewer/scene solves, so it waits for nothing: with the gate full it answers 503 with
    Retry-After, like the other solving routes, and solves nothing; a free slot lets it through."""
    from fastapi import FastAPI
    from fastapi.testclient import TestClient

    from flipflow.app.api.errors import ApiError, error_response
    from flipflow.app.api.service import Gate
    from flipflow.app.web.routes.viewer import viewer_router

    gate = Gate(1, "other solves")
    api = FastAPI()
    api.include_router(viewer_router(viewer, gate))
    api.add_exception_handler(ApiError, lambda request, exc: error_response(exc))
    token = "gatedtoken-123"
    body = {"token": token, "preset": "paper-printed", "params": {"speed_rpm": 710.0}}
    with TestClient(api) as http:
        held = gate.slot()  # another computation holds the only slot
        try:
            r = http.post("/api/viewer/scene", json=body)
            assert r.status_code == 503 and r.headers["retry-after"] == "2"
            assert viewer.scene_state(token) is None  # nothing solved, nothing remembered
        finally:
            held.release()
        r = http.post("/api/viewer/scene", json=body)
        assert r.status_code == 200, r.text
        assert r.json()["summary"]["speed_rpm"] == 710.0
        # the slot is given back after every request, also after a refused scenario
        bad = http.post("/api/viewer/scene", json={"token": token, "preset": "nope"})
        assert bad.status_code == 422
        gate.slot().release()  # would raise if a slot had leaked
        r = http.post("/api/viewer/scene", json={**body, "params": {"arc_angle_deg": 200.0}})
        assert r.status_code == 422
        gate.slot().release()
