"""Every plant module's docstring follows one template, and its right-hand side cites the book's equations.

The template (issue 8, "Readable physics"): the first line is "<Title>, Zak, *Systems and Control*,
<section> (<figures>), eq. (<numbers>)." with the eq./eqs. part where the plant's ``equations`` has book
numbers; then these headings, each alone on its line after a blank line, in this order:

- Equations: the book's equations in its notation and with its numbers; the docstring cites the plant's
  ``section`` (in the first line) and its ``equations`` verbatim (whitespace aside);
- Parameters: one entry a parameter, in the class's order, "    name = value unit: what it is; where it
  comes from" (continuation lines indented 8), the value its default, "book" in the entry for a book
  value, and otherwise the lead of its ``source`` (the text before the first ",", ":" or "(": "chosen",
  "Barto", "Boyce & DiPrima", ...);
- MuJoCo (a MuJoCo plant: it names its mjcf/ file) or Simulation (an OdePlant: it names its scipy method,
  and the closed form or DOP853 that is its reference);
- Checks: what the plant's CheckSpec adds and why its settings are what they are: each tolerance the spec
  sets ("<name>_tol = value", the value its own), its energy preset, and its no_energy reason.

Docstring lines fit in 110 characters.

The rule for equation references in the code: the right-hand side that the plant's module writes (``f``,
``f_truth`` and a population's ``growth``, whichever the class defines in its own module: a population's
``f`` is dynmodels.population's x * g(x)) must cite, in a comment, an equation number inside the range of
the plant's ``equations`` ("(1.33)"; "(1.62)-(1.79)" covers 1.62 to 1.79). Where ``equations`` has no book
number (an example's or exercise's equations, which the book leaves unnumbered: "Ex. 1.5 (Table 1.4)",
"x_dot = a x"), a comment must cite the example or exercise of ``section`` as "Ex. 1.N" instead.

A plant from outside the book (the other form): its class names the work its equations come from in
``citation`` (``citation = "Strogatz, *Nonlinear Dynamics and Chaos*"``; a book plant has none, and
"Zak, *Systems and Control*" is its citation), and ``section`` says where in that work. The first line is
then "<Title>, <citation>, <section> ..., eq. (<numbers>)." (the eq. part where ``equations`` has numbers
in parentheses, "(7.1.1)"); the headings and their rules are the book form's; and the right-hand side's
comments cite one of the numbers of ``equations`` verbatim, or where it has none, ``section`` verbatim.
"""

import inspect
import io
import re
import sys
import textwrap
import tokenize

from dynmodels.checkspec import CheckSpec, spec_class
from dynmodels.params import BOOK
from dynmodels.plant import MujocoPlant, OdePlant
from dynmodels.plants import plant_class

HEADINGS = ("Equations", "Parameters", "MuJoCo", "Simulation", "Checks")
WIDTH = 110
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?"
ENTRY = re.compile(rf"^    (\w+) = ({NUMBER})")
EQUATION = re.compile(r"\(1\.(\d+)\)")
NUMBERED = re.compile(r"\((\d+(?:\.\d+)+)\)")  # an equation number of any work: (7.1.1), (2.3)
BOOK_CITATION = "Zak, *Systems and Control*"


def _citation(cls) -> str | None:
    """The work a plant from outside the book cites (its class's ``citation``); None for a book plant."""
    return cls.citation


def _numbers(cls) -> list[str]:
    """The equation numbers the docstring must carry: the book's "(1.N)", or any "(N.M...)" of another work."""
    if _citation(cls) is None:
        return [f"(1.{n})" for n in EQUATION.findall(cls.equations)]
    return [f"({n})" for n in NUMBERED.findall(cls.equations)]


def _doc(name) -> str:
    return sys.modules[plant_class(name).__module__].__doc__ or ""


def _expected_headings(cls) -> list[str]:
    return ["Equations", "Parameters", "MuJoCo" if issubclass(cls, MujocoPlant) else "Simulation", "Checks"]


def _sections(doc: str) -> dict[str, str]:
    """Heading -> its text, up to the next heading."""
    lines = doc.splitlines()
    starts = [i for i, line in enumerate(lines) if line in HEADINGS and i > 0 and lines[i - 1] == ""]
    ends = starts[1:] + [len(lines)]
    return {lines[i]: "\n".join(lines[i + 1:j]) for i, j in zip(starts, ends)}


def _flat(text: str) -> str:
    return " ".join(text.split())


def _entries(text: str) -> list[tuple[str, str, str]]:
    """(name, value, the entry's whole text) of each "    name = value ..." line and its continuation lines."""
    entries, current = [], None
    for line in text.splitlines():
        match = ENTRY.match(line)
        if match:
            current = [match.group(1), match.group(2), line]
            entries.append(current)
        elif current is not None and line.startswith(" " * 8):
            current[2] += " " + line.strip()
        else:
            current = None  # a line outside any entry closes the one before
    return [tuple(e) for e in entries]


def _comments(func) -> list[str]:
    source = textwrap.dedent(inspect.getsource(func))
    return [tok.string for tok in tokenize.generate_tokens(io.StringIO(source).readline)
            if tok.type == tokenize.COMMENT]


def _rhs_functions(cls) -> list:
    """f, f_truth, growth: those the plant class defines in its own module."""
    found = []
    for attr in ("f", "f_truth", "growth"):
        func = getattr(cls, attr, None)
        if func is not None and func.__module__ == cls.__module__:
            found.append(func)
    return found


def test_headings_in_order(name):
    cls = plant_class(name)
    doc = _doc(name)
    found = [line for line in doc.splitlines() if line in HEADINGS]
    assert found == _expected_headings(cls), f"{cls.__module__}: headings {found}"
    assert list(_sections(doc)) == found, f"{cls.__module__}: a heading without a blank line before it"
    assert all(text.strip() for text in _sections(doc).values()), f"{cls.__module__}: an empty section"


def test_first_line_cites_the_book_or_the_plants_own_source(name):
    cls = plant_class(name)
    first = _doc(name).splitlines()[0]
    citation = _citation(cls)
    if citation is not None:
        assert isinstance(citation, str) and citation.strip() and citation != BOOK_CITATION, \
            f"{cls.__module__}: citation names the work a plant from outside the book comes from, got {citation!r}"
    assert f", {citation or BOOK_CITATION}, {cls.section}" in first, first
    assert first.endswith("."), first
    if _numbers(cls):
        assert re.search(r"eqs?\. \(\d+(\.\d+)+\)", first), first


def test_docstring_cites_the_equations(name):
    cls = plant_class(name)
    doc = _doc(name)
    assert _flat(cls.equations) in _flat(doc), f"{cls.__module__} does not cite {cls.equations!r}"
    equations = _sections(doc)["Equations"]
    for number in _numbers(cls):
        assert number in equations, f"{cls.__module__}: its Equations section lacks {number}"


def test_docstring_lines_fit(name):
    lines = ('"""' + _doc(name)).splitlines()  # the first line follows the opening quotes
    long = [(i + 1, len(line)) for i, line in enumerate(lines) if len(line) > WIDTH]
    assert not long, f"{plant_class(name).__module__}: lines over {WIDTH} characters (line, length): {long}"


def test_parameters_section_lists_every_parameter_with_its_value_and_source(name):
    cls = plant_class(name)
    entries = _entries(_sections(_doc(name))["Parameters"])
    assert [e[0] for e in entries] == [p.name for p in cls.parameters], f"{cls.__module__}: entries {entries}"
    for p, (_, value, text) in zip(cls.parameters, entries):
        assert float(value) == p.default, f"{cls.__module__}: {p.name} = {value}, the default is {p.default!r}"
        lead = "book" if p.source == BOOK else re.split(r"[,:(]", p.source)[0].strip()
        assert lead in text, f"{cls.__module__}: the entry of {p.name} does not say {lead!r}: {text!r}"


def test_realisation_section_names_the_model(name):
    cls = plant_class(name)
    sections = _sections(_doc(name))
    if issubclass(cls, MujocoPlant):
        assert f"mjcf/{cls.mjcf or cls.name + '.xml'}" in sections["MuJoCo"]
    else:
        text = sections["Simulation"]
        assert cls.solver["method"] in text
        closed = cls.exact_step is not OdePlant.exact_step
        assert ("closed form" if closed else "DOP853") in text, f"{cls.__module__}: say what the reference is"


def test_checks_section_explains_the_specs_settings(name):
    cls = plant_class(name)
    spec = spec_class(cls)
    text = _flat(_sections(_doc(name))["Checks"])
    own = {k: v for base in reversed(spec.__mro__) if issubclass(base, CheckSpec) and base is not CheckSpec
           for k, v in vars(base).items()}
    for attr, value in own.items():
        if attr.endswith("_tol"):
            match = re.search(rf"\b{attr} = ({NUMBER})", text)
            assert match and float(match.group(1)) == value, f"{cls.__module__}: Checks must give {attr} = {value}"
    if spec.energy_preset:
        assert f"``{spec.energy_preset}``" in text
    if spec.no_energy:
        assert "no_energy" in text


def test_rhs_cites_its_equations_in_comments(name):
    cls = plant_class(name)
    functions = _rhs_functions(cls)
    assert functions, f"{cls.__module__} writes no right-hand side (f, f_truth or growth) of its own"
    comments = " ".join(c for func in functions for c in _comments(func))
    if _citation(cls) is not None:  # a plant from outside the book: its own work's numbers, or its section
        cited = _numbers(cls) or [cls.section]
        assert any(c in comments for c in cited), \
            f"{cls.__module__}: no comment in {[f.__name__ for f in functions]} cites {' or '.join(cited)}"
        return
    numbers = [int(n) for n in EQUATION.findall(cls.equations)]
    if numbers:
        low, high = min(numbers), max(numbers)
        cited = [int(n) for n in EQUATION.findall(comments)]
        assert any(low <= n <= high for n in cited), \
            f"{cls.__module__}: no comment in {[f.__name__ for f in functions]} cites {cls.equations}"
    else:
        example = re.match(r"(?:Example|Exercise) (1\.\d+)", cls.section)
        assert example, f"{cls.__module__}: section {cls.section!r} names no example or exercise"
        assert f"Ex. {example.group(1)}" in comments, f"{cls.__module__}: no comment cites Ex. {example.group(1)}"
