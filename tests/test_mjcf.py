"""The MJCF is the plant: each hand-written mjcf/ file, opened as it is (in MuJoCo's viewer, say),
compiles to the model that ``load(name)`` builds with the default parameters."""

import copy
import re
from xml.etree import ElementTree
from xml.parsers import expat

import mujoco
import numpy as np
from conftest import MUJOCO

import dynmodels
from dynmodels import drawspec, plugins, sim

# Plugin configurations are text ("10" in the file, "10.0" once a plant writes repr(R)): compared as the
# numbers they hold, not byte for byte.
TEXT_FIELDS = {"plugin_attr", "plugin_attradr"}


def _numeric_fields(m):
    for name in dir(m):
        if name.startswith("_") or name in TEXT_FIELDS:
            continue
        value = getattr(m, name)
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
            yield name, value


def _plugin_config(m):
    words = bytes(m.plugin_attr).split(b"\0")[:-1]
    out = []
    for w in words:
        try:
            out.append(float(w))
        except ValueError:
            out.append(w.decode())
    return out


def test_raw_mjcf_compiles_to_the_default_plant(mujoco_name):
    p = dynmodels.load(mujoco_name)
    if p.uses_plugins:
        plugins.load()
    raw = mujoco.MjModel.from_xml_path(str(sim.mjcf_dir() / (p.mjcf or f"{mujoco_name}.xml")))
    checked = 0
    for field, value in _numeric_fields(raw):
        built = getattr(p.model, field)
        assert value.shape == built.shape, field
        np.testing.assert_allclose(value, built, rtol=1e-12, atol=0, err_msg=f"{mujoco_name}: {field}")
        checked += 1
    assert checked > 100  # every numeric array of the model, not a chosen few
    assert _plugin_config(raw) == _plugin_config(p.model)


# ---------------------------------------------------------------------------------------------------------
# Style of the hand-written MJCF, in the spirit of MuJoCo Menagerie's model_dir_test: every rule is checked
# on every MuJoCo plant's file (the ``mujoco_name`` fixture), and each exception is named below with why.

COMMON = ("common/visual.xml", "common/skybox.xml", "common/materials.xml")  # included in this order

# The top-level elements in their order; ``include`` may repeat (COMMON), every other one appears once.
ORDER = ("compiler", "option", "include", "extension", "default", "asset", "worldbody", "contact",
         "equality", "tendon", "actuator", "sensor", "keyframe")
REQUIRED = ("compiler", "option", "include", "default", "worldbody", "keyframe")

# Plants whose MJCF holds no <key name="default">, with why its state cannot be a MuJoCo keyframe (a
# state beyond qpos, qvel and act, say). None today: every plant's default state is one.
KEYFRAME_EXEMPT: dict[str, str] = {}

# A number with more significant digits than this is taken as hand-computed: the comment right before its
# element must say what it is (e.g. the cart-pole's 0.008333333333333333 = m l^2 / 3).
COMPUTED_DIGITS = 6


def _path(name):
    return sim.mjcf_dir() / (dynmodels.plants.plant_class(name).mjcf or f"{name}.xml")


def _root(path):
    return ElementTree.parse(path).getroot()


def _model_files():
    """Every MuJoCo plant's file, by plant."""
    return {n: _path(n) for n in MUJOCO}


def _colours(root):
    """The rgba values (as numbers) of the <material> elements of a file's <asset>."""
    return {tuple(float(v) for v in e.get("rgba").split()) for e in root.iter("material") if e.get("rgba")}


def test_every_mjcf_file_is_a_mujoco_plant():
    """No orphan model: each mjcf/*.xml is the file of a MuJoCo plant, so the rules below reach it."""
    files = {p.name for p in sim.mjcf_dir().glob("*.xml")}
    assert files == {p.name for p in _model_files().values()}


def test_keyframe_is_the_default_state(mujoco_name):
    """<key name="default"> is ``to_mujoco(x0)`` of ``load(name)`` (qpos, qvel, act to 1e-12), at t = 0
    with no input, and resetting to it gives back x0: a viewer's "default" key shows the plant's default
    run. A plant whose default state is no MuJoCo state is in KEYFRAME_EXEMPT with the reason."""
    p = dynmodels.load(mujoco_name)
    m = p.model
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "default")
    if mujoco_name in KEYFRAME_EXEMPT:
        assert key < 0, f"{mujoco_name} is in KEYFRAME_EXEMPT ({KEYFRAME_EXEMPT[mujoco_name]}) but has a key"
        return
    assert key >= 0, f"{mujoco_name}: no <key name=\"default\">; add one or list it in KEYFRAME_EXEMPT"
    assert m.nkey == 1
    qpos, qvel, act = p.to_mujoco(p.x0)
    for field, want in (("qpos", qpos), ("qvel", qvel), ("act", act)):
        np.testing.assert_allclose(getattr(m, f"key_{field}")[key], want, rtol=1e-12, atol=1e-12,
                                   err_msg=f"{mujoco_name}: key {field}")
    assert m.key_time[key] == 0 and not m.key_ctrl[key].any()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, key)
    np.testing.assert_allclose(p.from_mujoco(d.qpos, d.qvel, d.act), p.x0, rtol=1e-12, atol=1e-12)


def test_top_level_element_order(mujoco_name):
    """compiler, option, the COMMON includes (visual, skybox, materials, in that order), extension,
    default, asset, worldbody, contact, equality, tendon, actuator, sensor, keyframe (ORDER): those of
    REQUIRED present, none twice; the model is named after its file."""
    path = _path(mujoco_name)
    root = _root(path)
    assert root.tag == "mujoco" and root.get("model") == path.stem
    tags = [e.tag for e in root]
    assert all(t in ORDER for t in tags), tags
    assert [ORDER.index(t) for t in tags] == sorted(ORDER.index(t) for t in tags), tags
    assert all(tags.count(t) == 1 for t in tags if t != "include"), tags
    assert set(REQUIRED) <= set(tags), tags
    assert tuple(e.get("file") for e in root.iter("include")) == COMMON


def _indentation_errors(path):
    """Lines of ``path`` that break the 2-space rule: every tag or comment that begins a line begins it at
    2 spaces per level of nesting, every closing tag on a line of its own likewise; a line that continues a
    tag or comment is indented deeper than it; no tabs, no trailing blanks, no tag after another on a line."""
    text = path.read_text()
    lines = text.splitlines()
    errors, depth = [], [0]
    parser = expat.ParserCreate()

    def at(kind, level):
        row, col = parser.CurrentLineNumber, parser.CurrentColumnNumber
        line = lines[row - 1]
        if kind == "end" and not line[col:].startswith("</"):
            return  # a self-closing tag: checked where it starts
        if line[:col].strip() or col != 2 * level:
            errors.append(f"{path.name}:{row}: {kind} at column {col}, want {2 * level}")

    def start(name, attrs):
        at("tag", depth[0])
        depth[0] += 1

    def end(name):
        depth[0] -= 1
        at("end", depth[0])

    parser.StartElementHandler, parser.EndElementHandler = start, end
    parser.CommentHandler = lambda text: at("comment", depth[0])
    parser.Parse(text, True)
    opened = 0
    for row, line in enumerate(lines, 1):
        indent = len(line) - len(line.lstrip(" "))
        if "\t" in line or line != line.rstrip():
            errors.append(f"{path.name}:{row}: a tab or trailing blank")
        if line.lstrip().startswith("<"):
            opened = indent
        elif line.strip() and indent <= opened:
            errors.append(f"{path.name}:{row}: a continuation line not indented deeper than its tag")
    return errors


def test_two_space_indentation(mujoco_name):
    """The model's file and the common files it includes follow the 2-space rule (_indentation_errors)."""
    paths = [_path(mujoco_name)] + [sim.mjcf_dir() / f for f in COMMON]
    assert [e for p in paths for e in _indentation_errors(p)] == []


def test_defined_materials_textures_and_classes_are_used(mujoco_name):
    """Every material and texture a model's own <asset> defines is used in it, and every default class
    (it or a class nested in it) is named by some class or childclass; every material a geom names exists."""
    root = _root(_path(mujoco_name))
    common = [_root(sim.mjcf_dir() / f) for f in COMMON]
    used_materials = {e.get("material") for e in root.iter() if e.get("material")}
    used_textures = {e.get("texture") for e in root.iter("material") if e.get("texture")}
    for asset in root.iter("asset"):
        for e in asset:
            used = used_materials if e.tag == "material" else used_textures
            assert e.get("name") in used, f"{mujoco_name}: {e.tag} {e.get('name')!r} is never used"
    named = {e.get(a) for e in root.iter() if e.tag != "default" for a in ("class", "childclass") if e.get(a)}
    for d in root.iter("default"):
        if d.get("class"):
            family = {c.get("class") for c in d.iter("default")}
            assert family & named, f"{mujoco_name}: default class {d.get('class')!r} is never used"
    defined = {e.get("name") for r in [root, *common] for e in r.iter("material")}
    assert used_materials <= defined


# dm_control's reward visualisation (dm_control.suite.base) reads these by name and blends self,
# effector and target between the _default and _highlight colours: colour sources, on no geom; target
# awaits a goal marker.
REWARD_VIZ_MATERIALS = {f"{m}{s}" for m in ("self", "effector", "target") for s in ("_default", "_highlight")} | {
    "target"}


def test_common_materials_and_textures_are_shared():
    """A material or texture of mjcf/common is used by at least two models (a skybox by being one); a
    colour of one model only belongs in that model's own <asset>. REWARD_VIZ_MATERIALS are exempt."""
    roots = [_root(p) for p in _model_files().values()]
    for path in COMMON:
        for e in _root(sim.mjcf_dir() / path).iter():
            if e.tag not in ("material", "texture") or e.get("type") == "skybox" or \
                    e.get("name") in REWARD_VIZ_MATERIALS:
                continue
            if e.tag == "material":
                users = [r for r in roots if any(g.get("material") == e.get("name") for g in r.iter())]
            else:
                users = roots if any(m.get("texture") == e.get("name") for m in _root(sim.mjcf_dir() / path)
                                     .iter("material")) else []
            assert len(users) >= 2, f"{path}: {e.tag} {e.get('name')!r} is used by {len(users)} models"


def test_colours_are_materials(mujoco_name):
    """The colour rule: outside mjcf/common an rgba appears only on a <material> of the model's own <asset>
    (no geom, site or tendon sets one: a part's colour is its material, mostly through a default class),
    and such a colour is the model's own: neither a material of mjcf/common nor of another model has it.
    Colours shared by models are materials in mjcf/common/materials.xml."""
    root = _root(_path(mujoco_name))
    literal = [e.tag for e in root.iter() if e.get("rgba") is not None and e.tag != "material"]
    assert literal == [], f"{mujoco_name}: rgba on {literal}: use a material"
    elsewhere = set().union(*(_colours(_root(sim.mjcf_dir() / f)) for f in COMMON),
                            *(_colours(_root(p)) for n, p in _model_files().items() if n != mujoco_name))
    assert not _colours(root) & elsewhere, f"{mujoco_name}: a colour of another file: share a common material"


def test_decorated_colours_show(mujoco_name):
    """What a plant's draw spec's ``decorate`` writes into model.geom_rgba is what the scene draws, at rest and with a
    state (the stepper's poles, red and blue by their currents, grey at none): a geom it colours has no
    material, which would take over at MuJoCo's default rgba (the poles' zero-current grey)."""
    p = dynmodels.load(mujoco_name)
    m, drawing = p.model, drawspec.spec(p)
    touched = set()
    for level in (0.5, 0.0):
        d = mujoco.MjData(m)
        d.qvel[:], d.act[:] = level, level
        mujoco.mj_forward(m, d)
        decorated = copy.copy(m)
        drawing.decorate(decorated, d)
        touched |= set(np.flatnonzero((decorated.geom_rgba != m.geom_rgba).any(axis=1)))
        scene = mujoco.MjvScene(decorated, maxgeom=1000)
        mujoco.mjv_updateScene(decorated, d, mujoco.MjvOption(), mujoco.MjvPerturb(), mujoco.MjvCamera(),
                               mujoco.mjtCatBit.mjCAT_ALL, scene)
        drawn = {g.objid: g.rgba for g in scene.geoms[:scene.ngeom] if g.objtype == mujoco.mjtObj.mjOBJ_GEOM}
        for g in touched:
            np.testing.assert_array_equal(drawn[g], decorated.geom_rgba[g], err_msg=m.geom(g).name)
    if type(drawing).decorate is not drawspec.DrawSpec.decorate:
        assert touched, f"{mujoco_name}: decorate changes no colour at these states: test it at others"


def test_hand_computed_numbers_are_explained(mujoco_name):
    """A number of more than COMPUTED_DIGITS significant digits (a value worked out by hand, e.g.
    13888.888888888889 = I / N^2) has a comment right before its element saying what it is."""
    path = _path(mujoco_name)
    parser = expat.ParserCreate()
    last, errors = ["element"], []

    def start(name, attrs):
        for key, value in attrs.items():
            for word in value.split():
                digits = re.fullmatch(r"[-+]?(\d*)\.?(\d*)(?:[eE][-+]?\d+)?", word)
                if digits and len((digits[1] + digits[2]).strip("0")) > COMPUTED_DIGITS and last[0] != "comment":
                    errors.append(f"{path.name}:{parser.CurrentLineNumber}: {name} {key}={word!r}")
        last[0] = "element"

    def end(name):
        last[0] = "element"

    parser.StartElementHandler, parser.EndElementHandler = start, end
    parser.CommentHandler = lambda text: last.__setitem__(0, "comment")
    parser.Parse(path.read_text(), True)
    assert errors == [], "hand-computed numbers without a comment: " + "; ".join(errors)
