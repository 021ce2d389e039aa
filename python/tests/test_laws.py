"""Joint laws from Python: the built-in linear law's moment against its
closed form, and a linear law written in Python (through the public
vtable) against the built-in one, in the kernel and in a world's step."""
import math

import numpy as np
import pytest

import tubedem

# Table 2's copper tube: D = 8.24 mm, t = 0.64 mm, S = 0.2 / 7 m
D, T_WALL, S = 8.24e-3, 0.64e-3, 0.2 / 7


def joint(n_springs):
    return tubedem.joint_def(outer_radius=D / 2, wall=T_WALL, segment_length=S,
                             n_springs=n_springs)


def bent_inputs(phis):
    """Joint inputs with A at the identity and B rotated by phi (A's frame)
    about the joint's centre: the kernel then sees rotvec = phi."""
    inp = np.zeros(len(phis), tubedem.dtype("tubedem_joint_input"))
    for i, phi in enumerate(phis):
        a = np.linalg.norm(phi)
        axis = np.asarray(phi) / a if a > 0 else np.array([1.0, 0, 0])
        inp[i]["rot_a"] = (1, 0, 0, 0)
        inp[i]["rot_b"] = (math.cos(a / 2), *(math.sin(a / 2) * axis))
    return inp


def test_linear_moment_closed_form():
    # M = K alpha with K = kb N r^2 / 2 (the sum of y_i^2 over N springs at
    # radius r is N r^2 / 2 for N >= 3), and E = K alpha^2 / 2. The law uses
    # that closed form, so only round-off separates them: the C test asks
    # 1e-9, and so does this one (the inputs here are built in Python, whose
    # quaternion costs a few eps more).
    kb = 0.945e6
    law = tubedem.JointLaw("linear", kb=kb, cb=0.0)
    for n in (3, 4, 7, 20, 64):
        d = joint(n)
        K = kb * n * (D / 2) ** 2 / 2
        alphas = [1e-5, 1e-4, 1e-3, 1e-2]
        phis = [(a * math.cos(p), a * math.sin(p), 0.0) for a in alphas
                for p in np.linspace(0.1, 2 * math.pi, 7)]
        out, _ = law.evaluate(d, bent_inputs(phis))
        alpha = np.hypot(*np.array(phis)[:, :2].T)
        np.testing.assert_allclose(out["alpha"], alpha, rtol=1e-9)
        np.testing.assert_allclose(out["bend_moment"] / alpha, K, rtol=1e-9)
        np.testing.assert_allclose(out["moment"][:, 0], K * np.array(phis)[:, 0], rtol=1e-9,
                                   atol=1e-9 * K * 1e-5)
        np.testing.assert_allclose(out["energy"], 0.5 * K * alpha ** 2, rtol=1e-9)
        k_rot, c_rot = law.stiffness_bound(d)
        assert k_rot == pytest.approx(K, rel=1e-15)
        assert c_rot == 0.0


class PyLinear:
    """The linear law in Python: the generalised moment K phi_xy + C
    phi_xy' (K = kb N r^2 / 2), applied through tubedem_joint_apply_moment."""

    name = "py_linear"
    state_size = 0

    def __init__(self, kb, cb=0.0):
        self.kb, self.cb = kb, cb
        self.calls = 0

    def check(self, joint):
        if not self.kb >= 0:
            raise ValueError("kb = %g N/m: expected >= 0" % self.kb)
        if joint is not None and joint.n_springs < 3:
            raise ValueError("n_springs = %d: expected >= 3" % joint.n_springs)

    def evaluate(self, joint, kin, state_in, state_out, out):
        self.calls += 1
        r2n = joint.n_springs * joint.outer_radius ** 2 / 2
        m = np.zeros((len(kin), 3))
        m[:, :2] = self.kb * r2n * kin["bend"] + self.cb * r2n * kin["bend_rate"]
        tubedem.apply_moment(kin, m, out)
        out["alpha"] = kin["alpha"]
        out["theta"] = kin["alpha"] / 2
        out["d_max"] = 2 * joint.outer_radius * np.sin(kin["alpha"] / 2)
        out["bend_moment"] = np.hypot(out["moment"][:, 0], out["moment"][:, 1])
        out["energy"] = 0.5 * self.kb * r2n * kin["alpha"] ** 2

    def stiffness_bound(self, joint):
        r2n = joint.n_springs * joint.outer_radius ** 2 / 2
        return self.kb * r2n, self.cb * r2n


def test_python_law_matches_builtin_kernel():
    kb = 0.945e6
    py = tubedem.JointLaw(PyLinear(kb))
    builtin = tubedem.JointLaw("linear", kb=kb, cb=0.0)
    d = joint(20)
    rng = np.random.default_rng(3)
    phis = rng.uniform(-0.05, 0.05, (50, 3))
    phis[:, 2] *= 0.1
    inp = bent_inputs(phis)
    inp["vel_b"] = rng.normal(0, 0.01, (50, 3))
    a, _ = py.evaluate(d, inp)
    b, _ = builtin.evaluate(d, inp)
    # both add the same moment through the same public function; only the
    # order of the arithmetic of K phi differs: a few eps of the moment
    scale = np.abs(b["moment"]).max()
    for f in ("moment", "torque_a", "torque_b", "force_a", "force_b"):
        np.testing.assert_allclose(a[f], b[f], rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(a["energy"], b["energy"], rtol=1e-12)
    assert py.stiffness_bound(d) == pytest.approx(builtin.stiffness_bound(d), rel=1e-15)


def test_python_law_in_a_world_step():
    # A tube set swinging (segments moving up and down in turn) just above
    # a plane: the same run with the Python law and with the built-in one.
    # Forces agree to round-off, so after 3000 steps the states agree far
    # inside 1e-9 of the tube's length (they agree to 1e-16 m; a wrong
    # Python law would be off by a fraction of the swing, 0.1 mm).
    kb = 2e5

    def run(law):
        w = tubedem.World(dt=1e-6)
        cm = tubedem.ContactModel("linear", k_n=1e6)
        w.add_element("plane", cm)
        t = w.add_tube(law, outer_diameter=D, wall=T_WALL, length=0.2, n_segments=7,
                       n_springs=20, origin=(-0.1, 0, 0.0042), damping_ratio=0.05)
        seg = t.segments()
        seg["vel"][:, 2] = 0.3 * (-1.0) ** np.arange(7)
        t.set_segments(seg)
        w.step(3000)
        return t.segments(), t.joints(), w.step_count, len(w.contacts())

    pylaw = PyLinear(kb)
    a, ja, na, ca = run(tubedem.JointLaw(pylaw))
    b, jb, nb, cb = run(tubedem.JointLaw("linear", kb=kb))
    assert na == nb == 3000 and ca == cb
    assert pylaw.calls >= 3000  # the world called the Python law at every step
    assert np.abs(jb["alpha"]).max() > 1e-3  # the joints did bend
    np.testing.assert_allclose(a["pos"], b["pos"], rtol=0, atol=1e-9 * 0.2)
    np.testing.assert_allclose(ja["bend_moment"], jb["bend_moment"], rtol=0,
                               atol=1e-6 * jb["bend_moment"].max())


def test_python_law_refusal_and_exception():
    with pytest.raises(tubedem.errors.InvalidArgumentError, match="kb = -1 N/m: expected >= 0"):
        tubedem.JointLaw(PyLinear(-1.0))
    law = tubedem.JointLaw(PyLinear(1e5))
    with pytest.raises(ValueError, match="n_springs = 2: expected >= 3"):
        law.check_def(joint(2))

    class Broken(PyLinear):
        def evaluate(self, *args):
            raise RuntimeError("the law's own bug")

    w = tubedem.World(dt=1e-6, gravity=(0, 0, -9.81))
    bad = tubedem.JointLaw(Broken(1e5))
    t = w.add_tube(bad, n_segments=3)
    before = t.segments()
    with pytest.raises(RuntimeError, match="the law's own bug") as info:
        w.step(5)
    # the library refused the step (the law's outputs were made NaN), and
    # that refusal is the cause; the failed step left the world as it was
    assert isinstance(info.value.__cause__, tubedem.errors.NumericError)
    assert w.step_count == 0
    np.testing.assert_array_equal(t.segments(), before)
