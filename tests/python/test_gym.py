"""Gymnasium API: env checker, registration, compute_reward consistency, vector env."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import silp


@pytest.mark.parametrize("task", [1, 2, 3])
def test_env_checker_passes(task):
    env = gym.make(f"silp/Reach-Task{task}-v0")
    check_env(env.unwrapped, skip_render_check=True)


def test_compute_reward_equals_step_reward():
    env = silp.SilpReachEnv(task=2)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    ags, dgs, infos, rewards = [], [], [], []
    for _ in range(400):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 3))
        ags.append(obs["achieved_goal"])
        dgs.append(obs["desired_goal"])
        infos.append(info)
        rewards.append(r)
        if term or trunc:
            obs, _ = env.reset()
    got = env.compute_reward(np.array(ags), np.array(dgs), np.array(infos))
    np.testing.assert_array_equal(got, np.array(rewards))
    assert any(i["collided"] for i in infos)
    # Relabelled with another goal (HER): reward is -distance, +1 within err, -10 on collisions.
    g = np.array(ags[::-1])
    relabelled = env.compute_reward(np.array(ags), g, infos)
    d = np.linalg.norm(np.array(ags) - g, axis=-1)
    coll = np.array([i["collided"] for i in infos])
    np.testing.assert_array_equal(relabelled, np.where(coll, -10.0, np.where(d < 0.05, 1.0, -d)))


def test_reward_and_success_batches_are_the_envs_and_check_input():
    """silp.reward_batch / success_batch (Rust's RewardConfig) give Env.step's reward and
    terminated flag, keep any leading shape through compute_reward, and name bad input."""
    env, robot = silp.Env(task=2, seed=5), silp.Robot()
    s = env.reset()
    rng = np.random.default_rng(1)
    ee, goal, hit, rew, term = [], [], [], [], []
    for i in range(300):
        a = rng.uniform(-1, 1, 3)
        if i % 3:  # two steps in three head for the goal (Jacobian), so some episodes succeed
            step = np.linalg.lstsq(np.asarray(robot.jacobian(s[silp.obs.JOINTS])), s[silp.obs.GOAL] - s[silp.obs.EE], rcond=None)[0]
            a = np.clip(step / silp.ACTION_SCALE, -1, 1)
        s, r, terminated, truncated, collided, success, _ = env.step(a)
        ee.append(s[silp.obs.EE])
        goal.append(s[silp.obs.GOAL])
        hit.append(collided)
        rew.append(r)
        term.append(success)
        if terminated or truncated:
            s = env.reset()
    ee, goal, hit = np.array(ee), np.array(goal), np.array(hit)
    np.testing.assert_array_equal(silp.reward_batch(ee, goal, hit), np.array(rew))
    np.testing.assert_array_equal(silp.success_batch(ee, goal) & ~hit, np.array(term))
    assert hit.sum() >= 20 and np.sum(term) >= 3
    assert (np.array(rew)[term] == silp.SUCCESS_REWARD).all() and (np.array(rew)[hit] == silp.COLLISION_REWARD).all()
    # A 1 m radius turns the -distance rewards into successes.
    wide = silp.reward_batch(ee, goal, hit, success_radius=1.0)
    d = np.linalg.norm(ee - goal, axis=-1)
    np.testing.assert_array_equal(wide[~hit], np.where(d[~hit] < 1.0, 1.0, -d[~hit]))
    grid = silp.compute_reward(ee.reshape(3, 100, 3), goal.reshape(3, 100, 3), {"collided": hit.reshape(3, 100)})
    assert grid.shape == (3, 100)
    np.testing.assert_array_equal(grid.ravel(), np.array(rew))
    assert silp.is_success(goal[0], goal[0]).shape == ()
    with pytest.raises(silp.ShapeError, match="desired has 5"):
        silp.reward_batch(ee, goal[:5])
    with pytest.raises(silp.ShapeError, match=r"collided must have shape \(300,\)"):
        silp.reward_batch(ee, goal, np.zeros(3, bool))
    with pytest.raises(silp.NonFiniteError, match=r"achieved\[2, 1\]"):
        bad = ee.copy()
        bad[2, 1] = np.nan
        silp.success_batch(bad, goal)
    with pytest.raises(silp.NonFiniteError, match="overflows"):
        silp.reward_batch([[1e308, 0, 0]], [[-1e308, 0, 0]])
    with pytest.raises(silp.InvalidConfigError, match="success_radius"):
        silp.reward_batch(ee, goal, success_radius=0.0)


def test_reset_seed_reproducible():
    env = gym.make("silp/Reach-Task3-v0")
    a, _ = env.reset(seed=42)
    b, _ = env.reset(seed=42)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_vector_env_same_step_autoreset():
    venv = gym.make_vec("silp/Reach-Task2-v0", num_envs=8, vectorization_mode="vector_entry_point", max_steps=5)
    obs, _ = venv.reset(seed=1)
    assert obs["observation"].shape == (8, 12)
    seen_final = False
    for _ in range(6):
        obs, r, te, tr, info = venv.step(venv.action_space.sample())
        assert r.shape == (8,)
        if "final_obs" in info:
            seen_final = True
            m = info["_final_obs"]
            assert m.any()
            assert np.isfinite(info["final_obs"]["achieved_goal"][m]).all()
    assert seen_final


def test_render_mode_rejected():
    with pytest.raises(silp.UnknownNameError, match="rgb_array"):
        silp.SilpReachEnv(render_mode="human")


def test_rgb_array_frames_show_the_scene_and_follow_the_arm():
    from silp.render import GOAL_COLOR, HEIGHT, OBSTACLE_COLOR, WIDTH

    env = gym.make("silp/Reach-Task2-v0", render_mode="rgb_array")
    env.reset(seed=3)
    f0 = env.render()
    assert f0.shape == (HEIGHT, WIDTH, 3) and f0.dtype == np.uint8
    for color in (GOAL_COLOR, OBSTACLE_COLOR):
        assert (f0 == color).all(-1).sum() > 50, color  # in both views
    moved = 0
    for _ in range(5):
        env.step(np.array([1.0, 0.0, 0.0], np.float32))
        moved += int((env.render() != f0).any())
    assert moved == 5
    plain = gym.make("silp/Reach-Task2-v0")
    plain.reset(seed=0)
    assert plain.render() is None
    venv = silp.SilpVectorEnv(num_envs=3, render_mode="rgb_array")
    venv.reset(seed=1)
    frames = venv.render()
    assert len(frames) == 3 and all(f.shape == (HEIGHT, WIDTH, 3) for f in frames)
    assert (frames[0] != frames[1]).any()


def test_stable_baselines3_make_vec_env_and_its_rgb_render():
    """SB3's make_vec_env asks for render_mode="rgb_array" and falls back only on TypeError."""
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("silp/Reach-Task1-v0", n_envs=2, seed=0)
    venv.reset()
    venv.step(np.zeros((2, 3), np.float32))
    frames = venv.get_images()
    assert len(frames) == 2 and frames[0].shape == (240, 320, 3)
    venv.close()


def video_frames(path):
    """(frame count, (width, height)) of a video file, decoded by moviepy's ffmpeg reader."""
    from moviepy import VideoFileClip

    with VideoFileClip(str(path)) as clip:
        return sum(1 for _ in clip.iter_frames()), tuple(clip.size)


def test_gymnasium_record_video_writes_every_frame_of_an_episode(tmp_path):
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(gym.make("silp/Reach-Task2-v0", render_mode="rgb_array", max_steps=12), str(tmp_path / "videos"), name_prefix="silp")
    env.reset(seed=3)
    steps, done = 0, False
    while not done:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        steps += 1
        done = term or trunc
    env.close()
    (video,) = (tmp_path / "videos").glob("silp-episode-0.mp4")
    frames, size = video_frames(video)
    assert size == (320, 240)
    assert frames == steps + 1, (frames, steps)  # the reset frame and one per step


def test_stable_baselines3_vec_video_recorder(tmp_path):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecVideoRecorder

    venv = make_vec_env("silp/Reach-Task1-v0", n_envs=2, seed=0)
    venv = VecVideoRecorder(venv, str(tmp_path / "videos"), record_video_trigger=lambda step: step == 0, video_length=15, name_prefix="sb3")
    venv.reset()
    for _ in range(20):
        venv.step(np.zeros((2, 3), np.float32))
    venv.close()
    (video,) = (tmp_path / "videos").glob("sb3-step-0-to-step-15.mp4")
    frames, size = video_frames(video)
    assert frames >= 15
    assert size == (320, 480)  # SB3 tiles the two envs' 320×240 frames, one above the other


def test_stable_baselines3_her_replay_buffer_runs_unchanged():
    sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is installed by scripts/setup.sh")
    env = gym.make("silp/Reach-Task2-v0", max_steps=20)
    model = sb3.SAC(
        "MultiInputPolicy", env, replay_buffer_class=sb3.HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        learning_starts=64, batch_size=32, policy_kwargs={"net_arch": [16]}, seed=0, device="cpu",
    )
    model.learn(200)
    buf = model.replay_buffer
    assert buf.size() > 0
    # HER relabelled samples carry rewards computed by our compute_reward.
    sample = buf.sample(64)
    d = np.linalg.norm(sample.next_observations["achieved_goal"].numpy() - sample.observations["desired_goal"].numpy(), axis=-1)
    r = sample.rewards.numpy().ravel()
    ok = np.isclose(r, -d, atol=1e-5) | (r == 1.0) | (r == -10.0)
    assert ok.all()


def test_sb3_vec_env_over_the_native_vec_env_trains_sac_with_her():
    """silp.sb3.SB3VecEnv steps like SilpVectorEnv (same seeds, same transitions) and SB3's
    SAC with HerReplayBuffer trains on it unchanged, relabelling with our compute_reward."""
    sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is installed by scripts/setup.sh")
    from silp.sb3 import SB3VecEnv

    venv = SB3VecEnv(task=2, num_envs=4, seed=3, max_steps=20)
    ref = silp.VecEnv(task=2, num_envs=4, seed=3, max_steps=20)
    obs, want = venv.reset(), ref.reset(3)
    np.testing.assert_array_equal(obs["achieved_goal"], want[:, 3:6])
    rng, finished = np.random.default_rng(0), 0
    for _ in range(45):
        a = rng.uniform(-1, 1, (4, 3)).astype(np.float32)
        obs, rew, done, infos = venv.step(a)
        o2, r2, te, tr, co, fo = ref.step(a.astype(np.float64))
        np.testing.assert_array_equal(obs["observation"], o2[:, :12])
        np.testing.assert_allclose(rew, r2, rtol=1e-6)
        np.testing.assert_array_equal(done, te | tr)
        for i in np.flatnonzero(done):
            finished += 1
            np.testing.assert_array_equal(infos[i]["terminal_observation"]["achieved_goal"], fo[i, 3:6])
            assert infos[i]["TimeLimit.truncated"] == bool(tr[i] and not te[i])
    assert finished >= 4
    assert len(venv.get_images()) == 4
    model = sb3.SAC(
        "MultiInputPolicy", SB3VecEnv(task=2, num_envs=4, seed=0, max_steps=20), replay_buffer_class=sb3.HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        learning_starts=100, batch_size=32, policy_kwargs={"net_arch": [16]}, seed=0, device="cpu",
    )
    model.learn(240)
    assert model.num_timesteps == 240
    sample = model.replay_buffer.sample(64)
    d = np.linalg.norm(sample.next_observations["achieved_goal"].numpy() - sample.observations["desired_goal"].numpy(), axis=-1)
    r = sample.rewards.numpy().ravel()
    assert (np.isclose(r, -d, atol=1e-5) | (r == 1.0) | (r == -10.0)).all()


def test_gymnasium_conventions_spec_spaces_and_vector_infos():
    """The spec carries T, actions are float32 boxes, and the vector env's infos carry
    gymnasium's ``_key`` masks and a ``final_info`` for the envs that finished."""
    spec = gym.spec("silp/Reach-Task2-v0")
    assert spec.max_episode_steps == 100
    env = gym.make("silp/Reach-Task2-v0")
    assert env.action_space.dtype == np.float32
    venv = gym.make_vec("silp/Reach-Task2-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert venv.unwrapped.native.max_steps == 100
    venv.reset(seed=0)
    finals = 0
    for _ in range(120):
        _, _, term, trunc, infos = venv.step(venv.action_space.sample())
        assert infos["_is_success"].all() and infos["_collided"].all()
        done = term | trunc
        if done.any():
            finals += int(done.sum())
            np.testing.assert_array_equal(infos["_final_info"], done)
            np.testing.assert_array_equal(infos["final_info"]["_is_success"], done)
            assert not (infos["final_info"]["is_success"] & ~done).any()
        else:
            assert "final_info" not in infos
    assert finals >= 4
