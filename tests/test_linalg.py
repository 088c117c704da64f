"""Matrices and quaternions against closed forms and scipy's Rotation."""
import math

import numpy as np
import pytest
from hypothesis import given, strategies as st
from scipy.spatial.transform import Rotation

from shadelab.camera import Camera, fit_near_far
from shadelab.linalg import Quaternion, look_at, orthographic, perspective, scale, translate, window_from_ndc

angles = st.floats(-720, 720, allow_nan=False)


def test_scale_and_translate():
    assert np.allclose(scale(2.5) @ [1, -2, 3, 1], [2.5, -5, 7.5, 1])
    assert np.allclose(translate([1, 2, 3]) @ [1, 1, 1, 1], [2, 3, 4, 1])
    assert np.allclose(translate([1, 2, 3]) @ [1, 1, 1, 0], [1, 1, 1, 0])  # directions do not move


@given(st.lists(angles, min_size=3, max_size=3))
def test_quaternion_from_euler_matches_scipy_extrinsic_xyz(xyz):
    q = Quaternion.from_euler_xyz(xyz)
    expected = Rotation.from_euler("xyz", xyz, degrees=True).as_matrix()  # extrinsic: X first
    assert np.allclose(q.matrix3(), expected, atol=1e-12)


def test_quarter_turns_by_hand():
    # 90 degrees about Z takes x to y; about X takes y to z; about Y takes z to x.
    assert np.allclose(Quaternion.from_euler_xyz([0, 0, 90]).matrix3() @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(Quaternion.from_euler_xyz([90, 0, 0]).matrix3() @ [0, 1, 0], [0, 0, 1])
    assert np.allclose(Quaternion.from_euler_xyz([0, 90, 0]).matrix3() @ [0, 0, 1], [1, 0, 0])


@given(st.lists(angles, min_size=3, max_size=3))
def test_euler_round_trip_gives_the_same_rotation(xyz):
    q = Quaternion.from_euler_xyz(xyz)
    back = Quaternion.from_euler_xyz(q.to_euler_xyz())
    assert np.allclose(back.matrix3(), q.matrix3(), atol=1e-9)
    x, y, z = q.to_euler_xyz()
    assert -90 <= y <= 90 and -180 <= x <= 180 and -180 <= z <= 180


def test_gimbal_lock_angles_still_give_the_rotation():
    q = Quaternion.from_euler_xyz((30, 90, 10))
    assert np.allclose(Quaternion.from_euler_xyz(q.to_euler_xyz()).matrix3(), q.matrix3(), atol=1e-9)


def test_quaternion_product_composes_rotations():
    a, b = Quaternion.from_axis_angle((1, 2, 3), 40), Quaternion.from_axis_angle((-1, 0, 2), 75)
    ra = Rotation.from_rotvec(np.radians(40) * np.array([1, 2, 3]) / math.sqrt(14))
    rb = Rotation.from_rotvec(np.radians(75) * np.array([-1, 0, 2]) / math.sqrt(5))
    assert np.allclose((a * b).matrix3(), (ra * rb).as_matrix(), atol=1e-12)


def test_look_at_maps_eye_to_origin_and_target_down_minus_z():
    eye, target = np.array([1.0, 2.0, 5.0]), np.array([0.0, 0.5, 0.0])
    m = look_at(eye, target)
    assert np.allclose(m @ [*eye, 1], [0, 0, 0, 1])
    p = m @ [*target, 1]
    assert np.allclose(p[:2], 0) and p[2] == pytest.approx(-np.linalg.norm(target - eye))
    assert np.allclose(m[:3, :3] @ m[:3, :3].T, np.eye(3))


def test_perspective_maps_near_and_far_to_ndc_ends():
    near, far, fov, aspect = 0.5, 20.0, 60.0, 1.5
    p = perspective(fov, aspect, near, far)
    for z, ndc in ((-near, -1.0), (-far, 1.0)):
        c = p @ [0, 0, z, 1]
        assert c[2] / c[3] == pytest.approx(ndc)
    # The top of the frustum at depth d is at y = d tan(fov/2): NDC y = 1.
    d = 3.0
    c = p @ [0, d * math.tan(math.radians(fov / 2)), -d, 1]
    assert c[1] / c[3] == pytest.approx(1.0)
    c = p @ [d * math.tan(math.radians(fov / 2)) * aspect, 0, -d, 1]
    assert c[0] / c[3] == pytest.approx(1.0)


def test_orthographic_maps_the_box_to_the_cube():
    o = orthographic(-2, 4, -1, 3, 0.5, 10)
    assert np.allclose(o @ [-2, -1, -0.5, 1], [-1, -1, -1, 1])
    assert np.allclose(o @ [4, 3, -10, 1], [1, 1, 1, 1])


def test_window_puts_row_zero_at_the_top():
    assert window_from_ndc(-1.0, 1.0, -1.0, 800, 600) == (0.0, 0.0, 0.0)
    assert window_from_ndc(1.0, -1.0, 1.0, 800, 600) == (800.0, 600.0, 1.0)
    # The centre of pixel (0, 0) is at NDC (-1 + 1/800, 1 - 1/600).
    x, y, _ = window_from_ndc(-1 + 1 / 800, 1 - 1 / 600, 0.0, 800, 600)
    assert x == pytest.approx(0.5) and y == pytest.approx(0.5)


def test_orthographic_frames_like_perspective_at_the_target():
    cams = [Camera.fitted(p, 40.0, 5.0, np.zeros(3), 1.0, 1.0) for p in ("perspective", "orthographic")]
    y_top = 5.0 * math.tan(math.radians(20))
    for cam in cams:
        c = cam.clip_from_view() @ cam.view_from_world() @ [0, y_top, 0, 1]
        assert c[1] / c[3] == pytest.approx(1.0)


@given(st.floats(-100, 100), st.floats(1e-3, 100))
def test_near_far_are_positive_and_ordered(depth, radius):
    near, far = fit_near_far(depth, radius)
    assert 0 < near < far and math.isfinite(far)
