"""silp.Robot: FK, IK, Jacobian, f_s/f_a through the binding, and its errors."""

import numpy as np
import pytest

import silp


@pytest.fixture(scope="module")
def robot():
    return silp.Robot()


def random_joints(rng, robot, n):
    lim = robot.active_limits
    return rng.uniform(lim[:, 0], lim[:, 1], size=(n, 3))


def test_zero_pose_flange(robot):
    frames = robot.fk(np.zeros(6))
    flange = frames[robot.link_names.index("flange")]
    np.testing.assert_allclose(flange[:3, 3], [-0.8172, -0.2329, 0.0628], atol=1e-12)


def test_tcp_batch_matches_fk_and_points_down(robot):
    rng = np.random.default_rng(0)
    j = random_joints(rng, robot, 200)
    p = robot.tcp(j)
    assert p.shape == (200, 3)
    for k in range(0, 200, 20):
        f = robot.fk(robot.full_joints(j[k]))[robot.link_names.index("tcp")]
        np.testing.assert_allclose(f[:3, 3], p[k], atol=1e-9)
        np.testing.assert_allclose(f[:3, 2], [0, 0, -1], atol=1e-12)


def test_ik_round_trip_all_branches(robot):
    rng = np.random.default_rng(1)
    for j in random_joints(rng, robot, 100):
        p = robot.tcp(j)
        sols = robot.ik(p)
        assert sols.shape[1] == 3 and len(sols) >= 1
        np.testing.assert_allclose(robot.tcp(sols), np.broadcast_to(p, sols.shape), atol=1e-9)


def test_jacobian_finite_differences(robot):
    j = np.array([0.3, -1.1, 1.4])
    jac = robot.jacobian(j)
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (robot.tcp(j + e) - robot.tcp(j - e)) / (2 * h)
        np.testing.assert_allclose(jac[:, k], fd, atol=1e-7)


def test_f_s_f_a_inverse(robot):
    s = np.zeros((10, 15))
    s[:, :3] = [0.2, -1.5, 1.0]
    a = np.random.default_rng(2).uniform(-1, 1, (10, 3))
    s2 = robot.f_s(s, a)
    np.testing.assert_allclose(robot.f_a(s, s2), a, atol=1e-12)
    np.testing.assert_allclose(s2[:, 3:6], robot.tcp(s2[:, :3]), atol=1e-12)


def test_bad_inputs_raise_named_errors(robot, tmp_path):
    with pytest.raises(silp.ShapeError):
        robot.tcp(np.zeros(4))
    with pytest.raises(silp.NonFiniteError):
        robot.tcp(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(silp.ShapeError):
        robot.tcp("abc")
    with pytest.raises(ValueError):  # named errors are ValueErrors too
        robot.fk(np.zeros(5))
    with pytest.raises(silp.UrdfNotFoundError, match="nope.urdf"):
        silp.Robot(urdf=str(tmp_path / "nope.urdf"))
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(silp.UrdfError, match="bad.urdf"):
        silp.Robot(urdf=str(bad))
    with pytest.raises(silp.UrdfError):
        silp.Robot(tool_length=-1.0)
    # int lists and float32 arrays are converted, not rejected
    np.testing.assert_allclose(robot.tcp([0, -1, 1]), robot.tcp(np.array([0, -1, 1], dtype=np.float32)))
