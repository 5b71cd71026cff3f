"""Rendering: rgb_array frames, human mode, RecordVideo, copying, lazy pygame, the drawn content."""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # headless: no window ever appears

import copy  # noqa: E402
import math  # noqa: E402
import pickle  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

from uav_chase_env import ChaseConfig, UAVChaseEnv  # noqa: E402
from uav_chase_env.core import scenarios  # noqa: E402
from uav_chase_env.rendering import INSTALL_HINT, ChaseRenderer, world_prediction  # noqa: E402
from uav_chase_env.rendering import renderer as rmod  # noqa: E402
from uav_chase_env.rendering.geometry import RoadGrid, View, nice_length  # noqa: E402

from .conftest import HOVER, IDS  # noqa: E402

W, H = 640, 400


def _frame(**over):
    """A hand-made frame: chaser at the origin at 30 m, prey 10 m east."""
    f = {
        "t": 1.0, "step": 10,
        "chaser_pos": np.array([0.0, 0.0, 30.0]), "chaser_vel": np.array([5.0, 0.0, 0.0]),
        "prey_pos": np.array([10.0, 0.0]),
        "prey_track": np.stack([np.linspace(-10, 10, 11), np.zeros(11)], 1),
        "measurements": np.array([[5.0, 0.0], [4.0, 0.0]]), "measurement_ages": np.array([0.5, 0.6]),
        "fov_radius": 30.0 * math.tan(math.radians(60.0)), "in_fov": True,
        "waypoint": np.array([8.0, 0.0, 30.0]), "prediction": None,
    }
    f.update(over)
    return f


def _near(img, colour, tol=12):
    return (np.abs(img.astype(int) - np.array(colour)).max(axis=-1) <= tol)


@pytest.mark.parametrize("env_id", IDS, ids=["hover", "fixed_wing"])
def test_rgb_array_shape_dtype_after_reset_and_step(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (H, W, 3) and first.dtype == np.uint8 and first.flags.c_contiguous
    for _ in range(5):
        env.step(env.action_space.sample())
    later = env.render()
    assert later.shape == (H, W, 3) and later.dtype == np.uint8
    assert later.reshape(-1, 3).std(axis=0).sum() > 10  # a picture, not a blank
    assert not np.array_equal(first, later)  # the scene moved
    assert env.metadata["render_fps"] == 10
    env.close()


@pytest.mark.parametrize("env_id", IDS, ids=["hover", "fixed_wing"])
def test_check_env_with_render_check(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)  # also builds rgb_array and human envs from the spec and renders


def test_rendering_is_deterministic_and_reset_clears_trails():
    a = gym.make(HOVER, render_mode="rgb_array")
    a.reset(seed=3)
    for _ in range(20):
        a.step(a.action_space.sample())
        a.render()
    a.reset(seed=3)
    b = gym.make(HOVER, render_mode="rgb_array")
    b.reset(seed=3)
    # Same state, fresh trails: identical pixels (a stale chaser trail would differ).
    np.testing.assert_array_equal(a.render(), b.render())


def test_footprint_is_green_in_view_and_red_out_of_view():
    r = ChaseRenderer(ChaseConfig(), "rgb_array", inset_m=0)
    probe = (H // 2 - 60, W // 2 - 60)  # inside the 52 m disc, away from every marker
    green = r.render(_frame(in_fov=True))[probe]
    red = r.render(_frame(in_fov=False))[probe]
    assert green[1] > green[0] and red[0] > red[1]


def test_prediction_is_drawn_only_when_given():
    r = ChaseRenderer(ChaseConfig(scenario="random"), "rgb_array", inset_m=0)
    without = _near(r.render(_frame()), rmod.PRED).sum()
    r.reset()
    with_pred = _near(r.render(_frame(prediction=np.array([[-20.0, 20.0]]))), rmod.PRED)
    assert without == 0 and with_pred.sum() > 10
    ys, xs = np.nonzero(with_pred[:, : W - 200])  # ignore the legend (bottom right)
    view = View.following(np.zeros(2), r.view_width_m, W, H)
    px = view.to_px(np.array([-20.0, 20.0]))
    assert abs(xs.mean() - px[0]) < 12 and abs(ys.mean() - px[1]) < 12


def test_env_prediction_attribute_is_chaser_relative():
    env = gym.make(HOVER, render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    env.policy_prediction = np.array([3.0, -4.0])
    f = env._frame()
    np.testing.assert_allclose(f["prediction"], (env.state.chaser_pos[0, :2] + [3.0, -4.0])[None])
    env.policy_prediction = None
    assert env._frame()["prediction"] is None


def test_world_prediction_shapes_and_errors():
    assert world_prediction(None, np.zeros(3)) is None
    np.testing.assert_allclose(world_prediction([1.0, 2.0], np.array([10.0, 20.0, 30.0])), [[11.0, 22.0]])
    out = world_prediction([[1.0, 2.0], [np.nan, 0.0]], np.zeros(2))
    assert out.shape == (1, 2)
    assert world_prediction([[np.nan, 0.0]], np.zeros(2)) is None
    with pytest.raises(ValueError, match="policy_prediction"):
        world_prediction([1.0, 2.0, 3.0], np.zeros(2))
    with pytest.raises(ValueError, match="policy_prediction"):
        world_prediction("abc", np.zeros(2))


def test_offscreen_prey_gets_an_arrow():
    r = ChaseRenderer(ChaseConfig(scenario="random"), "rgb_array", inset_m=0)
    far = r.render(_frame(prey_pos=np.array([400.0, 0.0]), in_fov=False))
    right_edge = _near(far[:, W - 40:], rmod.OUT_OF_VIEW, tol=20)
    assert right_edge.sum() > 20


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_pickle_and_deepcopy_after_rendering(how):
    env = gym.make(HOVER, render_mode="rgb_array")
    env.reset(seed=1)
    env.step(env.action_space.sample())
    frame = env.render()
    assert env.unwrapped._renderer is not None
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert twin.unwrapped._renderer is None  # the viewer is dropped
    assert env.unwrapped._renderer is not None  # ... from the copy only
    again = twin.render()
    assert again.shape == frame.shape
    env.close()
    twin.close()


def test_vector_env_renders_a_frame_per_sub_env_as_the_single_env_draws_it():
    venv = gym.make_vec(HOVER, num_envs=2, vectorization_mode="vector_entry_point", render_mode="rgb_array")
    venv.reset(seed=0)
    singles = [gym.make(HOVER, render_mode="rgb_array") for _ in range(2)]
    for i, env in enumerate(singles):
        env.reset(seed=i)
    for k in range(3):  # the trails too: every step rendered, in both
        a = np.tile([0.3, -0.2 * k, 0.0], (2, 1))
        venv.step(a)
        frames = venv.render()
        assert isinstance(frames, tuple) and len(frames) == 2
        for i, env in enumerate(singles):
            env.step(a[i])
            np.testing.assert_array_equal(frames[i], env.render())
    venv.unwrapped.policy_prediction = np.zeros((2, 2))
    assert all(_near(f, rmod.PRED).sum() > 0 for f in venv.render())
    venv.unwrapped.policy_prediction = np.zeros(2)  # one prediction: sub-env 0's
    f0, f1 = venv.render()
    assert _near(f0, rmod.PRED).sum() > 0 and _near(f1, rmod.PRED).sum() == 0
    assert pickle.loads(pickle.dumps(venv.unwrapped))._renderers == {}
    venv.close()
    assert venv.unwrapped._renderers == {}


def test_gymnasium_vector_record_video_takes_the_vector_env(tmp_path):
    pytest.importorskip("moviepy", reason="gymnasium's RecordVideo needs moviepy")
    from gymnasium.wrappers.vector import RecordVideo

    venv = RecordVideo(gym.make_vec(HOVER, num_envs=2, vectorization_mode="vector_entry_point",
                                    render_mode="rgb_array", max_episode_steps=6),
                       str(tmp_path / "videos"), episode_trigger=lambda i: i == 0, disable_logger=True)
    venv.reset(seed=0)
    for _ in range(8):
        venv.step(np.zeros((2, 3)))
    venv.close()
    assert list((tmp_path / "videos").glob("*.mp4"))


def test_record_video_writes_a_file(tmp_path):
    pytest.importorskip("moviepy", reason="gymnasium's RecordVideo needs moviepy")
    from gymnasium.wrappers import RecordVideo

    folder = tmp_path / "videos"
    env = RecordVideo(gym.make(HOVER, render_mode="rgb_array", max_episode_steps=15), str(folder),
                      episode_trigger=lambda i: True, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_human_mode_headless_window_and_quit():
    import pygame

    env = gym.make(HOVER, render_mode="human")
    env.reset(seed=0)  # renders (opens the dummy window)
    assert env.render() is None
    r = env.unwrapped._renderer
    assert r._window is not None
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    env.step(env.action_space.sample())  # the user closed the window: the env keeps running
    assert r._window is None and r._window_closed
    env.step(env.action_space.sample())
    env.close()


def test_human_mode_without_a_usable_display_says_so():
    code = (
        "import gymnasium as gym, uav_chase_env\n"
        "env = gym.make('uav_chase_env/HoverChase-v0', render_mode='human')\n"
        "try:\n"
        "    env.reset(seed=0)\n"
        "except RuntimeError as e:\n"
        "    assert 'rgb_array' in str(e), e\n"
        "    raise SystemExit(3)\n"
    )
    environ = dict(os.environ, SDL_VIDEODRIVER="no_such_driver")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=environ)
    assert res.returncode == 3, res.stderr


def test_render_without_mode_warns_and_returns_none():
    env = gym.make(HOVER).unwrapped
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_render_before_reset_is_an_error():
    env = gym.make(HOVER, render_mode="rgb_array").unwrapped
    with pytest.raises(gym.error.ResetNeeded):
        env.render()


def test_no_render_mode_never_imports_pygame():
    code = (
        "import sys, gymnasium as gym, uav_chase_env\n"
        "import uav_chase_env.rendering\n"
        "env = gym.make('uav_chase_env/HoverChase-v0')\n"
        "env.reset(seed=0)\n"
        "for _ in range(20): env.step(env.action_space.sample())\n"
        "env.close()\n"
        "assert 'pygame' not in sys.modules, 'pygame was imported'\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


def test_missing_pygame_raises_clear_import_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "pygame", None)  # makes `import pygame` fail
    with pytest.raises(ImportError, match="uav-chase-env\\[render\\]") as info:
        ChaseRenderer(ChaseConfig(), "rgb_array")
    assert isinstance(info.value, gym.error.DependencyNotInstalled)
    assert INSTALL_HINT in str(info.value)


@pytest.mark.parametrize(
    "kwargs, match",
    [({"render_mode": "video"}, "render_mode"), ({"width": 10}, "width"), ({"supersample": 0}, "supersample"),
     ({"view_width_m": -1.0}, "view_width_m"), ({"inset_m": float("nan")}, "inset_m")],
)
def test_renderer_rejects_bad_arguments(kwargs, match):
    args = {"render_mode": "rgb_array", **kwargs}
    with pytest.raises(ValueError, match=match):
        ChaseRenderer(ChaseConfig(), **args)


def test_renderer_rejects_incomplete_frame():
    r = ChaseRenderer(ChaseConfig(), "rgb_array")
    with pytest.raises(ValueError, match="fov_radius"):
        r.render({"chaser_pos": np.zeros(3), "prey_pos": np.zeros(2), "in_fov": True})


def test_env_rejects_bad_render_mode():
    with pytest.raises(ValueError, match="render_mode"):
        UAVChaseEnv(render_mode="video")


def test_road_grid_matches_the_paper_scenario_routes():
    cfg = ChaseConfig()
    grid = RoadGrid.from_options(cfg.scenario_options)
    keys = np.arange(1, 9, dtype=np.uint64) * np.uint64(0x9E3779B97F4A7C15)
    tracks = scenarios.paper_tracks(keys, 450, 0.1, cfg.scenario_options)
    pts = tracks.reshape(-1, 2)
    bounds = (pts[:, 0].min() - 1, pts[:, 1].min() - 1, pts[:, 0].max() + 1, pts[:, 1].max() + 1)
    segs = np.array(grid.streets(bounds))
    # Distance of every prey sample to the nearest street centre line (segments are axis-aligned).
    dx = np.maximum(np.maximum(np.minimum(segs[:, 0], segs[:, 2])[None] - pts[:, :1],
                               pts[:, :1] - np.maximum(segs[:, 0], segs[:, 2])[None]), 0)
    dy = np.maximum(np.maximum(np.minimum(segs[:, 1], segs[:, 3])[None] - pts[:, 1:],
                               pts[:, 1:] - np.maximum(segs[:, 1], segs[:, 3])[None]), 0)
    dist = np.hypot(dx, dy).min(axis=1)
    radius = cfg.scenario_options["v_turn"] ** 2 / cfg.scenario_options["accel"]
    # Straights lie on a street; corner arcs cut inside by at most r (1 - 1/sqrt 2).
    assert dist.max() <= radius * (1 - 1 / math.sqrt(2)) + 1e-6
    assert np.median(dist) < 1e-6


def test_view_transform_and_scale_bar_lengths():
    v = View.following(np.array([100.0, 50.0]), 200.0, 400, 200)
    np.testing.assert_allclose(v.to_px(np.array([100.0, 50.0])), [200.0, 100.0])
    np.testing.assert_allclose(v.to_px(np.array([110.0, 60.0])), [220.0, 80.0])  # north is up
    assert v.bounds == (0.0, 0.0, 200.0, 100.0)
    assert [nice_length(x) for x in (9.9, 48.0, 60.0, 230.0)] == [5.0, 40.0, 50.0, 200.0]
    with pytest.raises(ValueError):
        nice_length(0.0)


def test_make_chase_gif_creates_both_outputs_folders(tmp_path):
    """--still's folder is made as --out's is, before the recording (it failed after the GIF)."""
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "make_chase_gif.py"
    gif, still = tmp_path / "a" / "chase.gif", tmp_path / "b" / "c" / "still.png"
    out = subprocess.run([sys.executable, str(script), "--out", str(gif), "--still", str(still),
                          "--seconds", "0.3", "--width", "64", "--colors", "16"], capture_output=True,
                         text=True, env=dict(os.environ, SDL_VIDEODRIVER="dummy"), check=False)
    assert out.returncode == 0, out.stderr
    assert gif.stat().st_size > 0 and still.stat().st_size > 0
