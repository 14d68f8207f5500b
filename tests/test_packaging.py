"""The built wheel works on its own: top-level names, packaged assets and weights, registration."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import textwrap
import zipfile
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

import skygrip_env

REPO = Path(__file__).resolve().parents[1]

# Run with ``-S``, then add the wheel's folder and this environment's site-packages
# *without* processing its .pth files (the editable install's finder would otherwise
# map the names to the repository).
_PROBE = textwrap.dedent("""
    import json, sys
    sys.path[:0] = [{target!r}]
    sys.path.append({purelib!r})
    import gymnasium as gym
    before = "SkyGrip-Align-v0" in gym.registry
    env = gym.make("skygrip_env:SkyGrip-Align-v0")  # Gymnasium imports skygrip_env, which registers
    obs, info = env.reset(seed=0)
    env.step(env.action_space.sample())
    import skygrip_env
    gym.register_envs(skygrip_env)
    env2 = gym.make("SkyGrip-Hover-v0")
    import skygrip_agents
    from skygrip_agents.perception import make_detector
    detector = make_detector("learned")
    print(json.dumps({{
        "registered_before_import": before,
        "module_file": sys.modules[env.unwrapped.__module__].__file__,
        "package_file": skygrip_env.__file__,
        "agents_file": skygrip_agents.__file__,
        "weights": str(detector.weights_path),
        "obs_shape": list(obs.shape),
        "hover_steps": env2.spec.max_episode_steps,
    }}))
""")


@pytest.fixture(scope="module")
def built_wheel(tmp_path_factory) -> Path:
    wheels = tmp_path_factory.mktemp("wheels")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "-w", str(wheels), str(REPO)], check=True, cwd=wheels, timeout=300)
    (wheel,) = wheels.glob("skygrip-*.whl")
    return wheel


@pytest.fixture(scope="module")
def installed_wheel(built_wheel, tmp_path_factory) -> Path:
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
                    str(built_wheel)], check=True, timeout=300)
    return target


@pytest.mark.slow
def test_wheel_top_level_names_are_the_projects_own(built_wheel):
    """No bare `agents` (it collides with other packages), no .pth hooks, no loose modules."""
    with zipfile.ZipFile(built_wheel) as wheel:
        names = wheel.namelist()
        (top_level_file,) = [n for n in names if n.endswith(".dist-info/top_level.txt")] or [None]
        top = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert top == {"skygrip_env", "skygrip_agents"}, top
    assert not [n for n in names if n.endswith(".pth")]
    for part in ("skygrip_env/assets/farm.xml", "skygrip_env/assets/quadrotor.xml", "skygrip_env/py.typed",
                 "skygrip_agents/py.typed", "skygrip_agents/perception/weights/center_net.pt",
                 "skygrip_agents/learning/recipes/ppo.yml", "skygrip_agents/learning/policies/index.yml"):
        assert part in names, part
    # Every subpackage of the tree is in the wheel (pyproject lists them by name).
    packages = {str(p.parent.relative_to(REPO)) for p in (REPO / "skygrip_agents").rglob("__init__.py")}
    assert packages <= {n.rsplit("/", 1)[0] for n in names if n.endswith("/__init__.py")}, packages


@pytest.mark.slow
def test_installed_wheel_registers_on_import_and_runs(installed_wheel, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.setdefault("MUJOCO_GL", "egl")
    probe = _PROBE.format(target=str(installed_wheel), purelib=sysconfig.get_paths()["purelib"])
    result = subprocess.run([sys.executable, "-S", "-c", probe], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert not report["registered_before_import"]  # no import hooks: registration is the import's
    for key in ("module_file", "package_file", "agents_file", "weights"):
        path = Path(report[key]).resolve()
        assert path.is_relative_to(installed_wheel.resolve()), (key, path)
        assert not path.is_relative_to(REPO), (key, path)
    assert report["obs_shape"] == [32] and report["hover_steps"] == 500


def test_gym_make_in_process_after_import():
    gym.register_envs(skygrip_env)
    assert set(skygrip_env.ENV_IDS) <= set(gym.registry)
    for env_id in skygrip_env.ENV_IDS:
        for name in (env_id, f"skygrip_env:{env_id}"):
            env = gym.make(name)
            try:
                obs, info = env.reset(seed=0)
                assert env.observation_space.contains(obs)
                if env_id in skygrip_env.MISSION_IDS:  # the mission truncates itself
                    assert env.spec.max_episode_steps is None and info["mission_time_limit"] > 0
                else:
                    assert env.spec.max_episode_steps > 0
            finally:
                env.close()


def test_agents_import_without_mujoco_or_dm_control():
    """The expert reads observations only: importing it (and skygrip_env's API) loads no simulator."""
    code = ("import sys, skygrip_env; from skygrip_agents import ExpertAgent; "
            "ExpertAgent.for_env('SkyGrip-Align-v0'); "
            "print(sorted(m for m in ('mujoco', 'dm_control', 'torch') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().splitlines()[-1] == "[]"


def test_lazy_api_names_resolve():
    for name in skygrip_env.__all__:
        assert getattr(skygrip_env, name) is not None, name


_TRAIN = textwrap.dedent("""
    import sys
    sys.path[:0] = [{target!r}]
    sys.path.append({purelib!r})
    from importlib.metadata import entry_points
    (script,) = [e for e in entry_points(group="console_scripts") if e.name == "skygrip-train"]
    assert script.value == "skygrip_agents.cli.train:main", script.value
    import skygrip_agents
    assert skygrip_agents.__file__.startswith({target!r}), skygrip_agents.__file__
    sys.argv = ["skygrip-train", "--algo", "ppo", "--env", "SkyGrip-Hover-v0", "--timesteps", "256",
                "--no-progress", "--out", "runs"]
    script.load()()
""")


@pytest.mark.slow
def test_installed_wheel_trains_from_its_packaged_recipe(installed_wheel, tmp_path):
    """An installed SkyGrip (no repository in sight) finds its recipes: skygrip-train runs from there."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.setdefault("MUJOCO_GL", "egl")
    code = _TRAIN.format(target=str(installed_wheel), purelib=sysconfig.get_paths()["purelib"])
    result = subprocess.run([sys.executable, "-S", "-c", code], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    (run,) = (tmp_path / "runs" / "ppo").glob("SkyGrip-Hover-v0_*")
    assert (run / "model.zip").is_file()
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["env_kwargs"] == {"terminate_on_success": False}  # the packaged recipe's Hover section
