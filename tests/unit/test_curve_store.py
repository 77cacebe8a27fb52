"""Curves kept on disk between processes (compare.curve_store): read back exactly, keyed by what
they depend on, never a source of a different answer."""
import numpy as np
import pytest

from compare import curve_store, orbits
from systems import make_system


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setenv("NFA_CACHE_DIR", str(tmp_path))
    orbits.forget()
    yield tmp_path
    orbits.forget()


def _arrays(c):
    return [np.concatenate([s.x_cos.ravel(), s.x_sin.ravel(), [s.omega, s.residual]]) for s in c.orbits()]


def test_a_stored_curve_reads_back_exactly(store, monkeypatch):
    system = make_system("duffing")
    first = orbits.curve("hb", system)
    assert len(list(store.iterdir())) == 1
    orbits.forget()
    lines = []
    again = orbits.curve("hb", system, announce=lines.append)
    assert "from " + str(store) in lines[0] and len(lines) == 1   # read, not followed
    assert again.describe() == first.describe() and again.covered == first.covered
    for a, b in zip(_arrays(first), _arrays(again), strict=True):
        assert np.array_equal(a, b)
    assert [s.stable for s in again.orbits()] == [s.stable for s in first.orbits()]
    # the orbit solved from the stored curve is the one solved from a followed curve
    stored = orbits.orbits_at("hb", system, "force", 0.03).pick().solution
    orbits.forget()
    monkeypatch.setenv("NFA_CACHE_DIR", "off")
    followed = orbits.orbits_at("hb", system, "force", 0.03).pick().solution
    assert stored.omega == followed.omega and np.array_equal(stored.x_cos, followed.x_cos)


def test_the_key_follows_the_system_and_the_code(store, monkeypatch):
    a, b = make_system("duffing"), make_system("duffing", k_nl=-0.4)
    def stored(solver, s, **kw):
        args = dict(scenario="baseline", harmonics=15, top=1.3, shaker=None) | kw
        return curve_store.key(solver, orbits.curve_key(solver, s, **args))

    assert stored("hb", a) == stored("hb", make_system("duffing"))
    assert stored("hb", a) != stored("hb", b)
    assert stored("hb", a) != stored("shooting", a)
    assert stored("hb", a) != stored("hb", a, harmonics=31) != stored("hb", a, top=1.4)
    before = stored("hb", a)
    monkeypatch.setattr(curve_store, "code_fingerprint", lambda solver: "edited source")
    assert stored("hb", a) != before


def test_off_unreadable_and_too_large_are_skipped(store, monkeypatch):
    system = make_system("duffing")
    c = orbits.curve("hb", system)
    (entry,) = store.iterdir()
    (entry / "up.npz").write_bytes(b"not a file")
    assert curve_store.load(entry.name) is None          # unreadable: followed again
    orbits.forget()
    assert orbits.curve("hb", system).describe() == c.describe()
    monkeypatch.setattr(curve_store, "MAX_BYTES", 10)
    assert not curve_store.save("k", {}, c.up, c.down)
    monkeypatch.setenv("NFA_CACHE_DIR", "off")
    assert curve_store.directory() is None and curve_store.load(entry.name) is None
