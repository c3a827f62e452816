"""Random TOML documents and option values: a valid config or one clean error, never a
traceback.

Documents are drawn over the real tables and field names (and some unknown ones), with
values of every TOML type, including NaN, infinities, huge integers, empty and nested
lists; a config that is accepted must also survive its own round trip (``to_dict`` →
``from_dict``), which is what checkpoints, sweeps and ``best.toml`` rely on.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from scarlet.backend.registry import get_backend
from scarlet.config.build_config import TABLES, BuildConfig, read_document
from scarlet.config.documents import apply_overrides
from scarlet.errors import ScarletError

SECTIONS = {table.title.strip("[]"): [o.name for o in table.options] for table in TABLES}
for name in ("spheres", "exact"):
    SECTIONS[name] = [o.name for o in get_backend(name).option_table.options]

scalars = st.one_of(
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.sampled_from([0, 1, 2, 3, -1, 10, 1000]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 0.5, 90.0, 180.0, 1e-4]),
    st.text(max_size=12),
    st.sampled_from(["sphere", "ellipsoid", "menger", "random", "uniform", "spheres", "exact",
                     "auto", "mesh", "none", "coacd", "core_cm", "max_length", "../x.stl"]),
)  # fmt: skip
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=6,
)


@st.composite
def tables(draw: st.DrawFn, section: str) -> dict:
    known = SECTIONS[section]
    keys = draw(st.lists(st.sampled_from(known) | st.text(max_size=8), max_size=5))
    return {key: draw(values) for key in keys}


#: A valid document that the random fields are laid over (so that they get checked).
BASE = {
    "core": {"shape": "sphere", "size": 10.0},
    "coating": [{"shape": "ellipsoid", "axes": [3.0, 2.0, 1.0]}],
    "sizes": {"values": [2.0, 3.0]},
}


@st.composite
def documents(draw: st.DrawFn) -> dict:
    """Random tables laid over :data:`BASE` (or over nothing), sometimes replacing a
    table with a value of another type, sometimes with a key of no table.
    """
    doc = {k: v if isinstance(v, dict) else list(v) for k, v in BASE.items()}
    if draw(st.integers(0, 3)) == 0:
        doc = {}
    for section in draw(st.lists(st.sampled_from(sorted(SECTIONS)), max_size=4, unique=True)):
        if section == "coating" and draw(st.booleans()):
            doc[section] = draw(st.lists(tables("coating"), max_size=3))
        elif draw(st.integers(0, 9)) == 0:
            doc[section] = draw(values)  # a table given as a value
        else:
            laid = doc.get(section)
            doc[section] = {**(laid if isinstance(laid, dict) else {}), **draw(tables(section))}
    if draw(st.integers(0, 4)) == 0:
        doc[draw(st.text(max_size=8))] = draw(values)
    return doc


def check(doc: dict, base: str = ".") -> None:
    """``doc`` gives a config that round-trips, or a ScarletError; nothing else."""
    try:
        config = BuildConfig.from_dict(doc, base)
    except ScarletError as exc:
        assert str(exc) and "\n" not in str(exc).strip()
        return
    again = BuildConfig.from_dict(config.to_dict(), base)
    assert again.to_dict() == config.to_dict()
    assert all(math.isfinite(s) and s > 0 for s in config.sizes.values or ())


@given(documents())
def test_random_documents_give_a_config_or_one_clean_error(doc):
    check(doc)


@given(
    documents(),
    st.dictionaries(
        st.sampled_from([f"{s}.{k}" for s, keys in SECTIONS.items() for k in keys])
        | st.text(max_size=10),
        values,
        max_size=3,
    ),
)
def test_random_overrides_give_a_config_or_one_clean_error(doc, overrides):
    try:
        changed = apply_overrides(doc, overrides)
    except ScarletError:
        return
    check(changed)


@given(st.text(max_size=200) | st.binary(max_size=200))
def test_random_file_contents_give_a_document_or_one_clean_error(content):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "config.toml"
        if isinstance(content, str):
            path.write_text(content, encoding="utf-8")
        else:
            path.write_bytes(content)
        try:
            doc = read_document(path)
        except ScarletError as exc:
            assert str(path) in str(exc)
            return
        check(doc, folder)
