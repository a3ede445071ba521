"""Arm drawings and animations: geometry read back from the axes, GIF frames and atomic writes."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib import animation  # noqa: E402
from PIL import Image  # noqa: E402

from robustarm.kinematics import DhChain, DhLink  # noqa: E402
from robustarm.report import arm_drawing  # noqa: E402
from robustarm.report.arm_drawing import animate_arm, draw_arm, is_planar, tip_path  # noqa: E402

from conftest import EXACT  # noqa: E402

PI = np.pi


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture
def planar():
    return DhChain((DhLink(a=1.0), DhLink(a=1.0)))


@pytest.fixture
def puma():
    a = [0, 0.4318, 0.0203, 0, 0, 0]
    d = [0, 0, 0.15005, 0.4318, 0, 0]
    alpha = [PI / 2, 0, -PI / 2, PI / 2, -PI / 2, 0]
    return DhChain(tuple(DhLink(a=ai, d=di, alpha=al) for ai, di, al in zip(a, d, alpha)))


def _origins(model, q):
    return model.link_frames(q)[:, :3, 3]


def test_planar_detection(planar, puma):
    assert is_planar(planar)
    assert not is_planar(puma)
    # a chain whose z axes flip (alpha = pi) still moves in the plane
    flipped = DhChain((DhLink(a=0.5, alpha=PI), DhLink(a=0.7)))
    assert is_planar(flipped)
    # an offset along z leaves the plane
    assert not is_planar(DhChain((DhLink(a=1.0, d=0.1), DhLink(a=1.0))))
    assert is_planar(planar, [[0.3, -1.2], [2.0, 0.5]])


def test_planar_drawing_passes_through_frame_origins(planar, rng):
    q = rng.uniform(-PI, PI, size=(3, 2))
    fig = draw_arm(planar, q, reference_path=np.zeros((4, 2)), actual_path=np.ones((4, 3)), title="planar")
    ax = fig.axes[0]
    assert ax.name != "3d"
    x, y = ax.get_lines()[0].get_data()
    expected = _origins(planar, q[0])
    np.testing.assert_allclose(np.column_stack([x, y]), expected[:, :2], **EXACT)
    # every configuration has its own links line, labelled for the legend
    link_lines = [line for line in ax.get_lines() if line.get_label().startswith("configuration")]
    assert len(link_lines) == 3
    for line, row in zip(link_lines, q):
        np.testing.assert_allclose(np.column_stack(line.get_data()), _origins(planar, row)[:, :2], **EXACT)
    alphas = [line.get_alpha() for line in link_lines]
    assert alphas == sorted(alphas, reverse=True) and alphas[0] > alphas[-1]
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    legend = [text.get_text() for text in ax.get_legend().get_texts()]
    assert "reference tip path" in legend and "actual tip path" in legend
    styles = {line.get_label(): line.get_linestyle() for line in ax.get_lines()}
    assert styles["reference tip path"] == "--" and styles["actual tip path"] == "-"
    assert any(patch.get_hatch() for patch in ax.patches)  # the base block


def test_spatial_drawing_passes_through_frame_origins(puma, rng):
    q = rng.uniform(-1.0, 1.0, size=(2, 6))
    fig = draw_arm(puma, q, labels=["start", "end"], show_joint_axes=True,
                   reference_path=tip_path(puma, np.linspace(q[0], q[1], 10)))
    ax = fig.axes[0]
    assert ax.name == "3d"
    xs, ys, zs = ax.get_lines()[0].get_data_3d()
    np.testing.assert_allclose(np.column_stack([xs, ys, zs]), _origins(puma, q[0]), **EXACT)
    assert ax.get_zlabel() == "z (m)"
    # equal aspect: cubic limits and box
    spans = [np.ptp(lim) for lim in (ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d())]
    np.testing.assert_allclose(spans, spans[0], rtol=1e-9)
    np.testing.assert_allclose(ax.get_box_aspect() / ax.get_box_aspect()[0], 1.0)
    assert [text.get_text() for text in ax.get_legend().get_texts()][:2] == ["start", "end"]


def test_draw_into_given_axes(planar):
    fig, ax = plt.subplots()
    assert draw_arm(planar, [0.1, 0.2], ax=ax) is fig
    np.testing.assert_allclose(np.column_stack(ax.get_lines()[0].get_data()),
                               _origins(planar, [0.1, 0.2])[:, :2], **EXACT)


def test_tip_path(puma, rng):
    q = rng.uniform(-1.0, 1.0, size=(5, 6))
    expected = np.array([puma.forward_kinematics(row)[:3, 3] for row in q])
    np.testing.assert_allclose(tip_path(puma, q), expected, **EXACT)
    assert tip_path(puma, q[0]).shape == (1, 3)


def test_validation(planar, puma, tmp_path):
    with pytest.raises(ValueError, match=r"configurations: expected shape \(2,\) or \(k, 2\).*got \(3,\)"):
        draw_arm(planar, [0.0, 0.1, 0.2])
    with pytest.raises(ValueError, match=r"q_samples: .*got \(4, 5\)"):
        tip_path(puma, np.zeros((4, 5)))
    with pytest.raises(ValueError, match=r"reference_path: expected shape \(k, 2\) or \(k, 3\), got \(5, 4\)"):
        draw_arm(planar, [0.0, 0.1], reference_path=np.zeros((5, 4)))
    with pytest.raises(ValueError, match="labels: expected 2 labels"):
        draw_arm(planar, np.zeros((2, 2)), labels=["one"])
    with pytest.raises(ValueError, match="ax: a spatial arm needs a 3-D axes"):
        draw_arm(puma, np.zeros(6), ax=plt.subplots()[1])
    for call in (lambda m: draw_arm(m, [0.0]), lambda m: is_planar(m), lambda m: tip_path(m, [0.0])):
        with pytest.raises(TypeError, match="model: expected a model with n_joints"):
            call(object())
    t = np.linspace(0.0, 1.0, 5)
    target = tmp_path / "arm.gif"
    with pytest.raises(ValueError, match=r"q: expected shape \(5, 2\).*got \(4, 2\)"):
        animate_arm(planar, t, np.zeros((4, 2)), target)
    with pytest.raises(ValueError, match=r"writer: expected one of \['gif', 'mp4'\], got 'avi'"):
        animate_arm(planar, t, np.zeros((5, 2)), target, writer="avi")
    with pytest.raises(TypeError):
        animate_arm(object(), t, np.zeros((5, 2)), target)
    assert list(tmp_path.iterdir()) == []


def test_mp4_without_ffmpeg_says_so(planar, tmp_path, monkeypatch):
    from robustarm.report import arm_drawing

    monkeypatch.setattr(arm_drawing, "ffmpeg_executable", lambda: None)
    with pytest.raises(RuntimeError, match="ffmpeg.*writer='gif'"):
        animate_arm(planar, [0.0, 1.0], np.zeros((2, 2)), tmp_path / "arm.mp4", writer="mp4")
    assert list(tmp_path.iterdir()) == []


def test_mp4_has_the_frames_and_duration(planar, tmp_path):
    from robustarm.report.arm_drawing import ffmpeg_executable

    if ffmpeg_executable() is None:
        pytest.skip("no ffmpeg and no imageio-ffmpeg (the video extra)")
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    t = np.linspace(0.0, 2.0, 30)
    q = np.column_stack([np.sin(t), 0.5 * np.cos(t)])
    # dpi 41 on 4 x 3 in gives 164 x 123 px: odd, which H.264 cannot take unpadded.
    path = animate_arm(planar, t, q, tmp_path / "arm.mp4", writer="mp4", fps=10, dpi=41, figsize=(4.0, 3.0))
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert frames == 30 and seconds == pytest.approx(3.0, abs=0.11)  # 30 frames at 10 fps
    assert [p.name for p in tmp_path.iterdir()] == ["arm.mp4"]  # the staging folder is gone


def test_default_frame_rate_plays_in_real_time(planar, tmp_path):
    from PIL import Image

    t = np.linspace(0.0, 2.0, 21)  # 21 frames over 2 s: 10 frames per second
    animate_arm(planar, t, np.column_stack([np.sin(t), np.cos(t)]), tmp_path / "arm.gif", dpi=30)
    with Image.open(tmp_path / "arm.gif") as gif:
        assert gif.info["duration"] == pytest.approx(100, abs=1)  # ms per frame


@pytest.mark.parametrize(("samples", "max_frames"), [(41, 12), (7, 200)])
def test_gif_frames_and_size(planar, tmp_path, samples, max_frames):
    t = np.linspace(0.0, 2.0, samples)
    q = np.column_stack([np.sin(t), 0.5 * np.cos(t)])
    target = tmp_path / "sub" / "planar.gif"
    out = animate_arm(planar, t, q, target, reference_path=tip_path(planar, q), max_frames=max_frames,
                      dpi=40, figsize=(4.0, 3.0))
    assert out == target
    with Image.open(target) as image:
        assert image.format == "GIF"
        assert image.n_frames == min(samples, max_frames)
        assert image.size == (160, 120)
    assert sorted(p.name for p in target.parent.iterdir()) == ["planar.gif"]  # no staging left behind
    assert plt.get_fignums() == []  # the animation's figure is closed


def test_spatial_gif(puma, tmp_path):
    t = np.linspace(0.0, 1.0, 8)
    q = np.outer(t, [0.8, -0.3, 0.2, 0.5, 0.5, 0.2])
    target = animate_arm(puma, t, q, tmp_path / "puma.anim", max_frames=5, dpi=30, figsize=(4.0, 4.0))
    with Image.open(target) as image:  # the suffix of the target does not matter
        assert (image.format, image.n_frames, image.size) == ("GIF", 5, (120, 120))


def test_failed_write_leaves_nothing(planar, tmp_path, monkeypatch):
    target = tmp_path / "arm.gif"
    target_old = tmp_path / "old.gif"
    calls = {"n": 0}
    original = animation.PillowWriter.grab_frame

    def failing(self, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError("disk full")
        return original(self, **kwargs)

    monkeypatch.setattr(animation.PillowWriter, "grab_frame", failing)
    t = np.linspace(0.0, 1.0, 10)
    with pytest.raises(OSError, match="disk full"):
        animate_arm(planar, t, np.zeros((10, 2)), target, dpi=20, figsize=(3.0, 3.0))
    assert calls["n"] == 3
    assert list(tmp_path.iterdir()) == []
    assert plt.get_fignums() == []
    # an existing file at the target is left untouched by a failed write
    target_old.write_bytes(b"previous")
    calls["n"] = 0
    with pytest.raises(OSError, match="disk full"):
        animate_arm(planar, t, np.zeros((10, 2)), target_old, dpi=20, figsize=(3.0, 3.0))
    assert target_old.read_bytes() == b"previous"
    assert [p.name for p in tmp_path.iterdir()] == ["old.gif"]


def test_module_api():
    assert set(arm_drawing.__all__) >= {"animate_arm", "draw_arm", "is_planar", "tip_path"}
