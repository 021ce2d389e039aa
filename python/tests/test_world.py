"""Worlds from Python: stepping with callbacks, the state blob and a
checkpoint file round trip (a restored world steps bit for bit as the one
saved), and refusals that leave the world unchanged."""
import os

import numpy as np
import pytest

import tubedem


def scene():
    """A copper tube lying on a plane, set swinging (segments moving up and
    down in turn): contacts with the plane, bending joints."""
    law = tubedem.JointLaw("combined")
    floor = tubedem.ContactModel("linear", k_n=1e6)
    w = tubedem.World(dt=1e-6)
    plane = w.add_element("plane", floor)
    t = w.add_tube(law, n_segments=7, origin=(-0.1, 0, 0.004125),
                   flags=["kb_from_ei", "cb_from_ratio"],
                   damping_ratio=0.1)
    seg = t.segments()
    seg["vel"][:, 2] = 0.02 * (-1.0) ** np.arange(7)
    t.set_segments(seg)
    return w, t, plane


def test_callbacks_and_stepping():
    w, t, plane = scene()
    seen = []
    w.set_callbacks(pre=lambda world, time: seen.append(("pre", time)),
                    post=lambda world, time: seen.append(("post", time)))
    w.step(50)
    assert w.step_count == 50
    assert [k for k, _ in seen] == ["pre", "post"] * 50
    # post sees the time after its step, pre the time before
    assert seen[-1][1] == pytest.approx(50 * 1e-6, rel=1e-12)
    assert seen[0][1] == 0.0

    # a true return value from post stops after that (completed) step
    w.set_callbacks(post=lambda world, time: world.step_count >= 60)
    with pytest.raises(tubedem.errors.CallbackStopError):
        w.step(100)
    assert w.step_count == 60

    # the world is locked in a callback: a change raises, and the step stops
    def change(world, time):
        world.dt = 5e-7

    w.set_callbacks(pre=change)
    with pytest.raises(tubedem.errors.LockedError, match="."):
        w.step(1)
    assert w.step_count == 60 and w.dt == 1e-6
    w.set_callbacks()
    w.step(1)
    assert w.step_count == 61


def test_state_and_checkpoint_round_trip(tmp_path):
    w, t, plane = scene()
    w.step(3000)  # in contact and bending by now
    assert len(w.contacts()) > 0
    path = tmp_path / "state.tdc"
    w.checkpoint_save(path, user=b"host bytes \x00\x01")
    blob = w.save_state()
    w.step(2000)
    ref_segments, ref_joints, ref_time = t.segments(), t.joints(), w.time

    # the same world, restored from the file: the same 2000 steps, bit for bit
    assert w.checkpoint_load(path) == b"host bytes \x00\x01"
    assert w.step_count == 3000
    w.step(2000)
    np.testing.assert_array_equal(t.segments(), ref_segments)
    np.testing.assert_array_equal(t.joints(), ref_joints)
    assert w.time == ref_time

    # a new world built by the same calls, from the blob
    w2, t2, _ = scene()
    w2.load_state(blob)
    w2.step(2000)
    np.testing.assert_array_equal(t2.segments(), ref_segments)
    assert w2.tubes() == [t2]

    # a corrupt file is refused, with the library's message, and changes nothing
    bad = tmp_path / "bad.tdc"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    bad.write_bytes(bytes(data))
    before = t2.segments()
    with pytest.raises(tubedem.errors.TubedemError, match=str(bad)):
        w2.checkpoint_load(bad)
    np.testing.assert_array_equal(t2.segments(), before)
    assert w2.step_count == 5000

    # a world built differently refuses the state
    w3 = tubedem.World(dt=1e-6)
    w3.add_tube(tubedem.JointLaw("linear"), n_segments=5)
    with pytest.raises(tubedem.errors.ParseError):
        w3.load_state(blob)
    assert w3.step_count == 0


def test_views_and_elements():
    w, t, plane = scene()
    w.step(3000)
    seg = t.segments()
    assert seg.dtype == tubedem.dtype("tubedem_body_state")
    pos = seg["pos"]
    assert pos.shape == (7, 3) and np.shares_memory(pos, seg)  # a view, not a copy
    # the library writes into the array it is given
    out = np.zeros_like(seg)
    assert t.segments(out=out) is out
    np.testing.assert_array_equal(out, seg)
    # unit quaternions, segments one segment length apart
    np.testing.assert_allclose(np.linalg.norm(seg["rot"], axis=1), 1, rtol=1e-12)
    info = t.info()
    gaps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    np.testing.assert_allclose(gaps, info["segment_length"], rtol=1e-3)
    # the plane holds the tube: its force on the plane points down and the
    # contact records add up to it
    f, _ = plane.force()
    rec = w.contacts()
    assert f[2] < 0
    np.testing.assert_allclose(-rec["force"].sum(axis=0), f, rtol=1e-9, atol=1e-12)
    e = w.energy()
    assert e["kinetic"] > 0 and set(e) == {"kinetic", "elastic", "gravity"}
