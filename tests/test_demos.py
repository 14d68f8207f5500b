"""Minari datasets of the expert: recorded, loaded back, replayed exactly; bad datasets named."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from skygrip_env import ConfigError


@pytest.fixture()
def minari_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "datasets"))
    return tmp_path / "datasets"


def test_two_episode_dataset_loads_back_and_replays_exactly(minari_dir):
    from skygrip_agents.learning import collect_demos, load_demos

    collect_demos("SkyGrip-Align-v0", 2, "skygrip/align/unit-v0", seed=7, ref_episodes=1)
    dataset = load_demos("skygrip/align/unit-v0")
    assert dataset.total_episodes == 2
    metadata = list(dataset.storage.get_episode_metadata([0, 1]))
    assert [int(m["seed"]) for m in metadata] == [7, 8]
    env = dataset.recover_environment()
    assert env.spec.id == "SkyGrip-Align-v0"
    assert dataset.recover_environment(eval_env=True).spec.id == "SkyGrip-Align-v0"
    for episode, meta in zip(dataset.iterate_episodes(), metadata, strict=True):
        assert set(episode.infos) == {"is_success", "ee_error", "flower_contact"}
        assert bool(episode.infos["is_success"][-1])  # the expert's episodes end in success
        obs, _ = env.reset(seed=int(meta["seed"]))
        replayed = [obs]
        for action in episode.actions:
            obs, *_ = env.step(action)
            replayed.append(obs)
        np.testing.assert_array_equal(np.array(replayed), episode.observations)
    meta = dataset.storage.metadata
    assert meta["ref_max_score"] > meta["ref_min_score"]


def test_existing_missing_and_corrupted_datasets_are_named(minari_dir):
    from skygrip_agents.learning import collect_demos, load_demos

    with pytest.raises(ConfigError, match="no Minari dataset 'skygrip/align/none-v0'.*collect_demos.py"):
        load_demos("skygrip/align/none-v0")
    collect_demos("SkyGrip-Align-v0", 1, "skygrip/align/broken-v0", seed=3, ref_episodes=1)
    with pytest.raises(ConfigError, match="exists already"):
        collect_demos("SkyGrip-Align-v0", 1, "skygrip/align/broken-v0", seed=3, ref_episodes=1)
    data = next(minari_dir.rglob("main_data.hdf5"))
    data.write_bytes(data.read_bytes()[:200])  # truncated
    with pytest.raises(ConfigError, match="cannot read the Minari dataset 'skygrip/align/broken-v0'"):
        load_demos("skygrip/align/broken-v0")


def test_rgbd_dataset_keeps_images_as_uint8(minari_dir):
    from skygrip_agents.learning import collect_demos, load_demos

    collect_demos("SkyGrip-Align-v0", 1, "skygrip/align/rgbd-v0", seed=2, ref_episodes=1,
                  env_kwargs={"obs_mode": "rgbd", "image_width": 32, "image_height": 24})
    episode = next(load_demos("skygrip/align/rgbd-v0").iterate_episodes())
    assert episode.observations["rgb"].dtype == np.uint8
    assert episode.observations["rgb"].shape[1:] == (24, 32, 3)
    assert episode.observations["depth"].dtype == np.float32
    assert gym.spaces.Box(0, 255, (24, 32, 3), np.uint8).contains(episode.observations["rgb"][0])
