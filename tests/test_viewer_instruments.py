"""The viewer's instruments, offscreen (pytest-qt): pin a reference, wipe, the difference
map and its measures, and the Plots dock following the material."""
import math

import numpy as np
import pytest
from matplotlib import colormaps
from skimage.color import deltaE_ciede2000, rgb2lab
from skimage.metrics import peak_signal_noise_ratio

from shadelab import Scene
from viewer_support import isolate, shown_window


@pytest.fixture(autouse=True)
def private_settings(tmp_path, monkeypatch):
    isolate(tmp_path, monkeypatch, warnings_fail=False)


@pytest.fixture
def window(qtbot):
    with shown_window(qtbot, Scene.default().updated({"tessellation.segments": 32})) as w:
        yield w


def shown(window):
    return window.viewport._array.copy()


def pinned_then_changed(window):
    """Pin the default frame, then switch to Phong: live and pinned now differ."""
    ref = window.reference
    assert window.render_now()
    ref.pin()
    # The reference is drawn from the scene as the live view is drawn while comparing (one
    # sample per pixel, no light marker in the pixels: issue 32), by a Renderer of its own:
    # the next live frame of the same scene is the same image.
    assert window.render_now()
    first = ref.live.copy()
    assert np.array_equal(ref.pinned, first) and ref.pinned_scene is window.scene
    window.apply({"material.model": "phong"})
    assert window.render_now()
    return ref, first


def test_pin_freezes_the_frame_and_its_scene(window, qtbot):
    ref, first = pinned_then_changed(window)
    assert ref.pinned_scene["material.model"] == "cook_torrance" and window.scene["material.model"] == "phong"
    assert np.array_equal(ref.pinned, first)  # the live change did not touch the reference
    assert not np.array_equal(ref.live, first)
    # The status bar shows the same measures as scikit-image on the two frames.
    qtbot.waitUntil(lambda: ref.measures is not None, timeout=10000)
    value, de_mean, de_max = ref.measures
    assert value == pytest.approx(peak_signal_noise_ratio(ref.live, ref.pinned, data_range=255), rel=1e-12)
    de = deltaE_ciede2000(rgb2lab(ref.live / 255.0), rgb2lab(ref.pinned / 255.0))
    assert de_mean == pytest.approx(de.mean(), rel=1e-9) and de_max == pytest.approx(de.max(), rel=1e-9)
    assert f"PSNR {value:.2f} dB" in ref.status.text() and f"{de_mean:.3f}" in ref.status.text()
    ref.clear()
    assert np.array_equal(shown(window), ref.live) and ref.status.text() == ""


def test_a_measure_of_an_earlier_frame_landing_late_is_dropped(window):
    """The measures run off the GUI thread: the pinned frame's ("identical"), still running
    when the next frame is composed, must not stand as that frame's."""
    ref = window.reference
    assert window.render_now()
    ref.pin()
    ref._measure()  # as the timer does, for the frame on screen (live == pinned)
    earlier = ref._serial
    window.apply({"material.model": "phong"})
    assert window.render_now()
    before = ref.status.text()  # (the last frame's line stays until this frame's measures are in)
    ref._measured(earlier, None, 0.0, 0.0)  # its result arrives now
    assert ref.measures is None and ref.status.text() == before


@pytest.mark.parametrize("split", [0.0, 0.5, 1.0])
def test_wipe_shows_live_left_and_the_reference_right(window, split):
    ref, first = pinned_then_changed(window)
    ref.split.setValue(round(split * 1000))
    image, live = shown(window), ref.live
    w = live.shape[1]
    x = round(split * w)
    assert np.array_equal(image[:, :x], live[:, :x])  # left of the split: live
    assert np.array_equal(image[:, x + 1:], first[:, x + 1:])  # right of it: the reference
    if 0 < x < w:
        assert (image[:, x] == 255).all()  # the split line
        # both halves hold pixels where live and reference differ, so both checks can fail
        assert (live[:, :x] != first[:, :x]).any() and (live[:, x + 1:] != first[:, x + 1:]).any()


def test_difference_toggle_shows_the_false_colour_difference(window):
    ref, first = pinned_then_changed(window)
    ref.difference.setChecked(True)
    image, live = shown(window), ref.live
    diff = np.abs(live.astype(int) - first.astype(int)).max(axis=2)
    top = diff.max()
    assert top > 0 and ref.difference_top == top
    magma = colormaps["magma"]
    same = diff == 0
    assert np.all(image[same] == np.round(np.array(magma(0.0)[:3]) * 255))
    i = np.unravel_index(diff.argmax(), diff.shape)
    assert np.array_equal(image[i], np.round(np.array(magma(1.0)[:3]) * 255))
    assert str(top) in ref.legend.text()
    ref.difference.setChecked(False)  # back to the wipe
    assert np.array_equal(shown(window)[:, :10], live[:, :10])


def test_a_resized_window_re_renders_the_reference_at_the_new_size(window, qtbot):
    ref, first = pinned_then_changed(window)
    window.apply({"material.model": "cook_torrance"})  # live = pinned scene again
    window.resize(1150, 820)  # (larger: at 900 x 640 the docks already hold the view at its least size)
    qtbot.waitUntil(lambda: ref.live is not None and ref.live.shape != first.shape, timeout=10000)
    assert window.render_now()
    assert ref.pinned.shape == ref.live.shape != first.shape
    assert np.array_equal(ref.pinned, ref.live)  # the same scene rendered at the same size


def test_wait_drawn_returns_once_matplotlib_has_drawn_the_new_curves(window):
    # draw_idle only schedules the Agg draw; the viewer benchmark's drag used to start
    # with it still pending and paid 1.3 s of it on the GUI thread.
    dock = window.plots
    window.apply({"material.model": "blinn_phong", "material.shininess": 25.0})
    assert window.render_now()
    assert dock.wait_drawn()
    assert dock.material.model == "blinn_phong" and dock.material.shininess == 25.0
    assert not dock.figure.stale  # a figure whose artists changed is stale until drawn


def test_plots_follow_the_material_and_the_probe_angle(window, qtbot):
    dock = window.plots
    window.apply({"material.model": "phong", "material.shininess": 10.0})
    assert window.render_now()
    qtbot.waitUntil(lambda: dock.material is not None and dock.material.model == "phong"
                    and dock.material.shininess == 10.0, timeout=120000)
    theta_v = np.arange(-90.0, 90.5, 1.0)
    expected = np.maximum(0, np.cos(np.radians(theta_v - 45.0))) ** 10
    assert np.allclose(dock.lobe_curves["phong"], expected, atol=1e-12)
    line = next(l for l in dock.figure.axes[0].get_lines() if l.get_label() == "phong")
    assert np.allclose(line.get_ydata(), expected, atol=1e-12)  # what is drawn
    assert dock.albedo_curves["phong"][0] == pytest.approx(2 / 11, abs=1e-9)  # A(0) = 2 / (n + 1)
    dock.set_probe_theta_l(30.0)
    qtbot.waitUntil(lambda: dock.shown is not None and dock.shown[1] == 30.0, timeout=120000)
    assert np.allclose(dock.lobe_curves["phong"], np.maximum(0, np.cos(np.radians(theta_v - 30.0))) ** 10)
    assert math.isclose(dock.theta_l, 30.0)
