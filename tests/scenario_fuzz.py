"""Generated bad input for the scenario loader (hypothesis strategies and the one check).

Three sources, as a careless user or an attacker would write them: random bytes, random YAML
(random documents dumped by PyYAML, and token soup rich in tags, anchors and brackets), and
mutations of the demo scenario (values replaced by random ones, keys deleted, added or doubled,
bytes cut, inserted or flipped). :func:`check` loads one input and returns how it ended; anything
but a valid scenario or an error of the project's family is a failure. ``tests/test_scenario_fuzz
.py`` runs a few hundred examples in ``make test``; ``tests/fuzz_scenarios.py`` (``make fuzz``)
runs tens of thousands and checks each input's time and the process's peak memory.
"""

from __future__ import annotations

import copy
from pathlib import Path

import yaml
from hypothesis import strategies as st

from wbc import scenario
from wbc.errors import WbcError

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenarios" / "warehouse_pick.yaml"
DEMO_TEXT = DEMO.read_text()
DEMO_DOC = yaml.safe_load(DEMO_TEXT)
MAX_INPUT_BYTES = 1 << 20


def check(data: bytes, folder: Path) -> str:
    """Load ``data`` as a scenario file in ``folder``: ``"valid"`` or the error's class name.

    Raises:
        Whatever the loader raised that is not a :class:`wbc.errors.WbcError`.
    """
    path = folder / "fuzz.yaml"
    path.write_bytes(data[:MAX_INPUT_BYTES])
    try:
        scenario.load(path)
    except WbcError as exc:
        return type(exc).__name__
    return "valid"


# ------------------------------------------------------------------------------ values
_NUMBERS = st.one_of(
    st.integers(), st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-20.0, 20.0), st.sampled_from([0, 1, -1, 1e-300, 1e300, 10**400, 2**63, 0.5]))
_SCALARS = st.one_of(st.none(), st.booleans(), _NUMBERS,
                     st.text(max_size=20), st.sampled_from(
                         ["fetch", "tiago", "box_1", "bin_1", "shelf_a", "tuck", "../../x",
                          "robot.yaml", "map.yaml", "", " ", "x" * 300]))
VALUES = st.recursive(_SCALARS, lambda children: st.one_of(
    st.lists(children, max_size=5),
    st.dictionaries(st.one_of(st.text(max_size=8), st.sampled_from(list(DEMO_DOC))), children,
                    max_size=5)), max_leaves=20)

# ------------------------------------------------------------------------------ random bytes
RANDOM_BYTES = st.one_of(
    st.binary(max_size=2048),
    st.builds(lambda chunk, n: (chunk * n)[:MAX_INPUT_BYTES],
              st.binary(min_size=1, max_size=64), st.integers(1, 20_000)))

# ------------------------------------------------------------------------------ random YAML
_TOKENS = ["[", "]", "{", "}", ": ", ", ", "- ", "\n", "\n  ", " ", "&a ", "*a", "&b ", "*b",
           "!!float ", "!!int ", "!!bool ", "!!timestamp ", "!!binary ", "!!str ", "!!map ",
           "!!seq ", "!!set ", "!!omap ", "!!python/object:os.system ", "!x ", "? ", "| ", "> ",
           "'", '"', "# c", "1e3", "1e-3", "0x1F", "0o17", "1_000", "12:30:00", "2001-12-14",
           ".inf", "-.nan", "~", "<<: *a", "---", "...", "%YAML 1.1", "version", "robot",
           "world", "task", "name", "9" * 50, "\t", "\\", "\x00", "\u00e9", "\ufeff"]
YAML_TOKEN_SOUP = st.lists(st.sampled_from(_TOKENS), max_size=200).map(
    lambda tokens: "".join(tokens).encode("utf-8"))


def _dump(doc, flow: bool) -> bytes:
    return yaml.safe_dump(doc, default_flow_style=flow, allow_unicode=True).encode("utf-8")


RANDOM_YAML = st.one_of(
    st.builds(_dump, VALUES, st.booleans()),
    st.builds(_dump, st.dictionaries(st.sampled_from(list(DEMO_DOC)), VALUES, max_size=10),
              st.booleans()),
    YAML_TOKEN_SOUP,
    st.builds(lambda depth, op: (b"a: " + op[0] * depth + op[1] * depth),
              st.integers(1, 100_000), st.sampled_from([(b"[", b"]"), (b"{a: ", b"}")])))


# ------------------------------------------------------------------------------ mutations
def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


DEMO_PATHS = [p for p in _paths(DEMO_DOC) if p]


def _get(doc, path):
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def demo_mutation(draw) -> bytes:
    """The demo scenario with 1 to 4 structural mutations, then maybe a few byte edits."""
    doc = copy.deepcopy(DEMO_DOC)
    for _ in range(draw(st.integers(1, 4))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _get(doc, path[:-1])
        key = path[-1]
        op = draw(st.sampled_from(["replace", "nudge", "delete", "add", "copy"]))
        if op == "replace":
            parent[key] = draw(VALUES)
        elif op == "nudge" and isinstance(parent[key], (int, float)) and not isinstance(
                parent[key], bool):
            parent[key] = parent[key] + draw(st.floats(-3.0, 3.0))
        elif op == "delete":
            del parent[key]
        elif op == "add" and isinstance(parent, dict):
            parent[draw(st.text(max_size=10))] = draw(VALUES)
        elif op == "copy" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[key]))
    text = yaml.safe_dump(doc, default_flow_style=draw(st.booleans()), sort_keys=False)
    data = bytearray(text.encode("utf-8"))
    for _ in range(draw(st.integers(0, 3))):
        if not data:
            break
        i = draw(st.integers(0, len(data) - 1))
        edit = draw(st.sampled_from(["cut", "insert", "flip", "dup_line"]))
        if edit == "cut":
            del data[i:i + draw(st.integers(1, 40))]
        elif edit == "insert":
            data[i:i] = draw(st.one_of(st.binary(max_size=8), st.sampled_from(
                [t.encode() for t in _TOKENS])))
        elif edit == "flip":
            data[i] = draw(st.integers(0, 255))
        else:  # a line repeated: duplicate keys
            start = data.rfind(b"\n", 0, i) + 1
            end = data.find(b"\n", i)
            line = bytes(data[start:end if end >= 0 else len(data)])
            data[start:start] = line + b"\n"
    return bytes(data)


DEMO_TEXT_EDITS = st.builds(
    lambda old, new: DEMO_TEXT.replace(old, new, 1).encode("utf-8"),
    st.sampled_from(["0.001", "180.0", "box_1", "bin_1", "fetch", "[9.0, 7.45, 0.83, 0.0]",
                     "warehouse_pick", "12.0", "0.05", "tuck", "200", "true", "- pick",
                     "version: 1", "task:", "size: [0.4, 0.4]"]),
    st.sampled_from(["1e-3", "!!float x", "!!int", "!!bool y", "!!timestamp z", "&a 1", "*a",
                     "1" + "0" * 400, "-1", ".nan", ".inf", "~", "[]", "{}", "../../x",
                     "[9.0, 7.79, 0.83, 0.0]", "[4.0, 7.8, 0.1, 0]", "1.0e+306", "0x10",
                     "\"\\ud800\"", "\t", "{a: [{b: [{c: [1]}]}]}"]))

MUTATIONS = st.one_of(demo_mutation(), DEMO_TEXT_EDITS)
SOURCES = {"random_bytes": RANDOM_BYTES, "random_yaml": RANDOM_YAML, "demo_mutations": MUTATIONS}
