"""Every MuJoCo video of the gallery keeps its parts in the frame and on their tracks (issue 22).

Each frame of the gallery's run (the tour's: the check run's x0 and input, the ghost on) is taken as a
scene (``render.shots``, the very geoms ``render.frames`` draws) and every geom of it, the model's, the
drawn links (springs, dampers, input arrows) and the ghost's, is projected through the video's camera
onto the 640x480 frame: it must lie inside, at every frame. Planes are infinite, and a draw spec names in
``unframed`` the few geoms a frame may cut (a road or rail longer than the view); the trace, a record of the
path behind, is left out. The projection is checked against MuJoCo's own renderer (its segmentation
image) first, so that a wrong projection cannot pass a part that leaves the frame. The parts a draw spec
says touch (``touching``: a mass on its rod or track) touch at every frame, and those it keeps ``apart``
(the quarter car's wheel and its road, the drawn trace) never pass through each other.
"""

from __future__ import annotations

import functools
from fnmatch import fnmatch

import mujoco
import numpy as np
import pytest

import dynmodels
from dynmodels import drawspec, render, tour
from dynmodels.checkspec import spec
from dynmodels.plant import MujocoPlant
from dynmodels.plants import names, plant_class

MUJOCO = [n for n in names() if issubclass(plant_class(n), MujocoPlant)]
SIZE = (640, 480)  # the gallery's frame
FPS = 30
EDGE_PX = 1.0  # a part may reach the frame's border by a pixel: the projection's own rounding
COVERED = 0.25  # a moving part with a quarter of its outline under the overlay's text: a corner clipped reads
CALIBRATION_PX = 2.5  # the sampled silhouette against MuJoCo's rasterised one: pixel centres, antialiasing

Geom = mujoco.mjtGeom


def _sphere_directions(n: int = 96) -> np.ndarray:
    """n unit vectors spread evenly over the sphere (a Fibonacci lattice), with the six axes."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5 ** 0.5) * k
    ring = np.sqrt(1 - z ** 2)
    dirs = np.column_stack([ring * np.cos(phi), ring * np.sin(phi), z])
    return np.vstack([dirs, np.eye(3), -np.eye(3)])


DIRS = _sphere_directions()
ALONG = 9  # samples along a capsule's or cylinder's length and a box's edges: a share under a box means it
RING = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 48, endpoint=False)),
                        np.sin(np.linspace(0, 2 * np.pi, 48, endpoint=False)), np.zeros(48)])


def surface_points(g) -> np.ndarray | None:
    """World points on the surface of the scene geom ``g`` (its silhouette, to within the sampling),
    None for a plane (infinite). Sizes as a scene holds them (not the model's): a capsule's and a
    cylinder's (radius, radius, half-length), an ellipsoid's and a box's half-sizes."""
    size = np.asarray(g.size, float)
    kind = g.type
    if kind == Geom.mjGEOM_PLANE:
        return None
    if kind == Geom.mjGEOM_SPHERE:
        local = size[0] * DIRS
    elif kind == Geom.mjGEOM_ELLIPSOID:
        local = size * DIRS
    elif kind == Geom.mjGEOM_CAPSULE:  # its two caps, and rings along its length
        local = np.vstack([size[0] * DIRS + np.outer(np.sign(DIRS[:, 2]), [0, 0, size[2]]),
                           *[size[0] * RING + [0, 0, z] for z in np.linspace(-size[2], size[2], ALONG)]])
    elif kind == Geom.mjGEOM_CYLINDER:  # rings along its length, its two end rims among them
        local = np.vstack([size[0] * RING + [0, 0, z] for z in np.linspace(-size[2], size[2], ALONG)])
    elif kind == Geom.mjGEOM_BOX:  # points along its twelve edges
        s = np.linspace(-1, 1, ALONG)
        edges = [np.column_stack([s, np.full(ALONG, j), np.full(ALONG, k)])[:, np.roll([0, 1, 2], r)]
                 for r in range(3) for j in (-1, 1) for k in (-1, 1)]
        local = size * np.vstack(edges)
    elif kind in (Geom.mjGEOM_ARROW, Geom.mjGEOM_ARROW1, Geom.mjGEOM_ARROW2):
        # along its z from pos, size[2] * ARROW_DRAWN long: a shaft of radius size[0], then over the last
        # third a cone from 1.62 times that radius to its tip (measured on MuJoCo's segmentation image)
        length, r = size[2] * ARROW_DRAWN, size[0]
        profile = [(0.0, r), (2 / 3 * length, r), (2 / 3 * length, 1.62 * r), (length, 0.0)]
        local = np.vstack([radius * RING + [0, 0, z] for z, radius in profile])
    else:
        raise AssertionError(f"no surface sampling for scene geom type {kind}: add it to surface_points")
    return np.asarray(g.pos, float) + local @ np.asarray(g.mat, float).reshape(3, 3).T


ARROW_DRAWN = 0.5  # MuJoCo draws an arrow geom of size[2] L only L / 2 long (dynmodels.render.draw_links)


def project(scene, points: np.ndarray, size=SIZE) -> tuple[np.ndarray, np.ndarray]:
    """(pixels (n, 2) as (column, row) from the top-left corner, depth along the view (n,)) of world
    points seen by the scene's camera (the eyes' average), through the frustum that mjr_render sets up
    for a viewport of ``size``."""
    cam = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])
    forward, up = np.asarray(cam.forward, float), np.asarray(cam.up, float)
    right = np.cross(forward, up)
    rel = points - np.asarray(cam.pos, float)
    depth = rel @ forward
    near = cam.frustum_near
    xs, ys = (rel @ right) * near / depth, (rel @ up) * near / depth
    half_h = 0.5 * (cam.frustum_top - cam.frustum_bottom)
    half_w = cam.frustum_width if cam.frustum_width else half_h * size[0] / size[1]
    ndc_x = (xs - cam.frustum_center) / half_w
    ndc_y = (ys - 0.5 * (cam.frustum_top + cam.frustum_bottom)) / half_h
    return np.column_stack([(ndc_x + 1) / 2 * size[0], (1 - ndc_y) / 2 * size[1]]), depth


def geom_name(model, g) -> str | None:
    """The model geom a scene geom draws (the ghost's too), or None for a drawn link."""
    if g.objtype != mujoco.mjtObj.mjOBJ_GEOM or g.objid < 0:
        return None
    return model.geom(g.objid).name or f"geom {g.objid}"


TRACE = "trace"  # in a draw spec's ``apart``: the drawn trace's rods (the quarter car's road), not a geom


def signed_distance(model, data, geom: int, points: np.ndarray) -> np.ndarray:
    """The signed distance (negative inside) from world points to the model geom ``geom`` (a sphere,
    capsule, cylinder or box) where ``data`` has it."""
    local = (points - data.geom_xpos[geom]) @ data.geom_xmat[geom].reshape(3, 3)
    size, kind = model.geom_size[geom], model.geom_type[geom]
    if kind == Geom.mjGEOM_SPHERE:
        return np.linalg.norm(local, axis=1) - size[0]
    if kind == Geom.mjGEOM_CAPSULE:
        axial = np.clip(local[:, 2], -size[1], size[1])
        return np.linalg.norm(local - np.outer(axial, [0, 0, 1]), axis=1) - size[0]
    if kind == Geom.mjGEOM_CYLINDER:
        q = np.column_stack([np.hypot(local[:, 0], local[:, 1]) - size[0], np.abs(local[:, 2]) - size[1]])
    elif kind == Geom.mjGEOM_BOX:
        q = np.abs(local) - size
    else:
        raise AssertionError(f"no signed distance for geom type {kind}: add it to signed_distance")
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)


def trace_distance(model, data, geom: int, rods) -> float:
    """The least distance from the model geom ``geom`` to the trace's rods (capsules of a scene), each
    sampled at 17 points along its axis (the trace's points are a frame's travel apart: centimetres)."""
    best = np.inf
    for g in rods:
        axis = np.asarray(g.mat, float).reshape(3, 3)[:, 2] * float(g.size[2])
        points = np.asarray(g.pos, float) + np.outer(np.linspace(-1, 1, 17), axis)
        best = min(best, float(signed_distance(model, data, geom, points).min()) - float(g.size[0]))
    return best


@functools.cache
def gallery_shots(name: str) -> list:
    """The tour's run of a MuJoCo plant, frame by frame: for each frame the time, the framed geoms as
    (what, pixels) and the touching/apart distances (copied out: ``shots`` refills one scene)."""
    plant = dynmodels.load(name)
    drawing = drawspec.spec(plant)
    x0, length, u = tour.gallery_run(plant)
    ids = {n: mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_GEOM, n)
           for pair in drawing.touching + drawing.apart for n in pair[:2] if n != TRACE}
    missing = [n for n, i in ids.items() if i < 0]
    assert not missing, f"{name}: the draw spec names geoms the model lacks: {missing}"
    out = []
    speed = render.video_speed(plant, None)
    for shot in render.shots(plant, x0=x0, seconds=length, u=u, fps=FPS, ghost=True):
        scene, framed = shot.scene, []
        boxes = render.overlay_rects(SIZE, drawing, shot.t, shot.x, shot.u, shot.x_book, speed,
                                     render.clock_decimals(speed, FPS))
        for part in ("model", "links", "ghost"):  # the trace is a record of the path behind: left out
            for i in range(*shot.parts[part]):
                g = scene.geoms[i]
                what = geom_name(shot.model, g)
                if what is not None and any(fnmatch(what, pattern) for pattern in drawing.unframed):
                    continue
                points = surface_points(g)
                if points is None:
                    continue
                pixels, depth = project(scene, points)
                covered = 0.0  # the share of a moving part under the overlay's text: hidden as if off the frame
                if part != "model" or g.category == mujoco.mjtCatBit.mjCAT_DYNAMIC:
                    for x0, y0, x1, y1 in boxes:
                        covered += float(np.mean((pixels[:, 0] > x0) & (pixels[:, 0] < x1)
                                                 & (pixels[:, 1] > y0) & (pixels[:, 1] < y1)))
                framed.append((f"{part} {what or 'link'}", pixels, depth, covered))

        rods = [scene.geoms[i] for i in range(*shot.parts["trace"])]
        touching = [(a, b, mujoco.mj_geomDistance(shot.model, shot.data, ids[a], ids[b], 10.0, None))
                    for a, b in drawing.touching]
        apart = []
        for pair in drawing.apart:
            a, b = pair[:2]
            dist = (trace_distance(shot.model, shot.data, ids[a], rods) if b == TRACE else
                    mujoco.mj_geomDistance(shot.model, shot.data, ids[a], ids[b], 10.0, None))
            apart.append((a, b, dist, pair[2] if len(pair) > 2 else drawspec.TOUCH_TOLERANCE))
        out.append((shot.t, framed, touching, apart))
    return out


def test_every_mujoco_plant_is_framed_here():
    assert len(MUJOCO) >= 10 and "cartpole" in MUJOCO and "logistic" not in MUJOCO


@pytest.mark.parametrize("name", MUJOCO)
def test_the_projection_is_the_renderers(name):
    """The sampled silhouettes projected here against MuJoCo's segmentation image of the same scene: each
    geom's pixels lie within its projected box (to CALIBRATION_PX), and most of the boxes' sides match (a
    geom partly hidden behind another shows fewer pixels, never more: a rod's ends inside its balls)."""
    plant = dynmodels.load(name)
    x0, length, _ = tour.gallery_run(plant)
    half = length / 2  # the gallery run's middle: its inputs' arrows drawn
    u = spec(plant).input(plant.grid(half)) if plant.inputs else None
    *_, shot = render.shots(plant, x0=x0, seconds=half, u=u, fps=FPS)
    m = shot.model
    with mujoco.Renderer(m, SIZE[1], SIZE[0], max_geom=render.MAX_GEOM) as r:
        r.enable_segmentation_rendering()
        mujoco.mjv_updateScene(m, shot.data, mujoco.MjvOption(), None, render.video_camera(m, plant),
                               mujoco.mjtCatBit.mjCAT_ALL, r.scene)
        scene, n_model = r.scene, r.scene.ngeom
        drawing = drawspec.spec(plant)
        links = drawing.links(m, shot.data)  # as shots drew them (its trace aside)
        render.draw_links(scene, links, drawing.link_radius)
        types = [int(scene.geoms[j].type) for j in range(scene.ngeom)]
        checked = arrows = 0
        for i in range(scene.ngeom):
            g = scene.geoms[i]
            points = surface_points(g)
            link = i >= n_model
            if points is None or (g.objtype != mujoco.mjtObj.mjOBJ_GEOM and not link):
                continue
            pixels, depth = project(scene, points)
            lo, hi = pixels.min(axis=0), pixels.max(axis=0)
            if (depth <= 0).any() or np.any(lo < 0) or np.any(hi > SIZE) or np.any(hi - lo < 4):
                continue  # not wholly in the frame (the visible part's box is another), or a sliver
            for j, kind in enumerate(types):  # geom i alone: nothing in front of it
                scene.geoms[j].type = kind if j == i else int(Geom.mjGEOM_NONE)
            seg = r.render()
            # a link is no model geom: MuJoCo's segmentation gives it object type 0 (the background: -1)
            rows, cols = np.nonzero(seg[..., 1] == 0 if link else seg[..., 0] == g.objid)
            for j, kind in enumerate(types):
                scene.geoms[j].type = kind
            seen_lo, seen_hi = np.array([cols.min(), rows.min()]), np.array([cols.max() + 1, rows.max() + 1])
            match = np.all(np.abs(seen_lo - lo) <= CALIBRATION_PX) and np.all(np.abs(seen_hi - hi) <= CALIBRATION_PX)
            what = f"link {i}" if link else f"geom {m.geom(g.objid).name!r}"
            assert match, (f"{name}: {what} drawn over {seen_lo}-{seen_hi} px, projected "
                           f"{lo.round(1)}-{hi.round(1)}")
            checked += 1
            arrows += g.type == int(Geom.mjGEOM_ARROW)
    drawn = sum(kind == "arrow" for kind, _, _ in links)
    assert checked >= 2 and (arrows or not drawn), f"{name}: {checked} geoms compared, {arrows} of {drawn} arrows"


@pytest.mark.parametrize("name", MUJOCO)
def test_every_part_stays_in_the_frame(name):
    """Every geom (the model's, the drawn links', the ghost's; planes and the draw spec's ``unframed``
    aside) inside the 640x480 frame, in front of the camera and clear of the overlay's boxes
    (``render.overlay_rects``), at every frame of the gallery's run."""
    worst, under = {}, {}
    for t, framed, _, _ in gallery_shots(name):
        for what, pixels, depth, covered in framed:
            over = max(float(-pixels.min()), float((pixels - SIZE).max()), 0.0)
            if (depth <= 0).any():
                over = np.inf
            if covered > COVERED:
                under.setdefault(what, (t, covered))
                under[what] = (under[what][0], max(under[what][1], covered))
            if over > EDGE_PX and over > worst.get(what, (0.0, 0.0))[1]:
                worst[what] = (t, over)
    report = ", ".join(f"{what} by {over:.0f} px at t = {t:.2f} s" for what, (t, over) in sorted(worst.items()))
    assert not worst, f"{name}: parts leave the frame: {report}"
    hidden = ", ".join(f"{what} from t = {t:.2f} s (up to {share:.0%})" for what, (t, share) in sorted(under.items()))
    assert not under, f"{name}: parts pass under the overlay's text: {hidden}"


def _declares_contact(name: str) -> bool:
    drawing = drawspec.spec_class(plant_class(name))
    return bool(drawing.touching or drawing.apart)


@pytest.mark.parametrize("name", [n for n in MUJOCO if _declares_contact(n)])
def test_parts_meant_to_touch_touch_and_none_pass_through(name):
    tol = drawspec.TOUCH_TOLERANCE
    for t, _, touching, apart in gallery_shots(name):
        for a, b, dist in touching:
            assert dist <= tol, f"{name}: {a} and {b} are {dist * 1e3:.1f} mm apart at t = {t:.2f} s"
        for a, b, dist, allowed in apart:
            assert dist >= -allowed, f"{name}: {a} passes {-dist * 1e3:.1f} mm into {b} at t = {t:.2f} s"
