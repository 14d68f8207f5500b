"""The shipped policies: trained models packaged with ``skygrip_agents`` (``pretrained:NAME``).

A policy lives in ``policies/<env_id>/<algo>/`` (beside this module) and holds
``model.zip``, optionally ``vecnormalize.pkl`` (the observation statistics saved
with the model), ``config.yml`` (its hyperparameters), ``args.yml`` (the training
arguments, ``algo`` among them), ``command.txt`` (the command that trained it) and
``result.json`` (its evaluate.py summary on the report seeds). A folder counts as
shipped when it has ``model.zip`` (stable-baselines3) or ``policy.pt`` (a BC or DAgger
policy of :mod:`skygrip_agents.learning.imitation`, folders ``bc`` and ``dagger``, or the
camera-only student of :mod:`skygrip_agents.learning.student`, folder ``student``).
:func:`~skygrip_agents.learning.loaders.pretrained_agent` builds the agent of one.
``policies/index.yml`` maps each env id to its best from-scratch RL policy::

    SkyGrip-Hover-v0:
      rl: ppo

so ``pretrained:rl`` (``evaluate.py --agent pretrained:rl``) names that policy and
``pretrained:ALGO`` names a shipped algorithm directly. Every function takes
``root=`` (a policies folder; default :data:`POLICIES`, read at call time).
"""

from __future__ import annotations

from pathlib import Path

from skygrip_env import ENV_IDS, ConfigError

__all__ = ["POLICIES", "ALIASES", "available", "policy_dir", "read_index", "policy_algo"]

POLICIES = Path(__file__).resolve().parent / "policies"  # the package's policies folder
ALIASES = ("rl",)  # names resolved through index.yml
MODEL = "model.zip"
TORCH_MODEL = "policy.pt"  # BC / DAgger policies (skygrip_agents.learning.imitation) and the student


def read_index(root: Path | None = None) -> dict[str, dict[str, str]]:
    """``index.yml`` of ``root``: env id -> {alias: algo}; empty if there is none.

    A malformed index raises :class:`skygrip_env.ConfigError`.
    """
    import yaml  # the train extra

    path = _root(root) / "index.yml"
    if not path.is_file():
        return {}
    try:
        index = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"the policy index {path} is not valid YAML: {exc}") from exc
    if not isinstance(index, dict) or not all(isinstance(v, dict) for v in index.values()):
        raise ConfigError(f"the policy index {path} must map env ids to {{rl: ALGO}}, got {index!r}")
    return {str(env): {str(k): str(v) for k, v in aliases.items()} for env, aliases in index.items()}


def available(env_id: str | None = None, *, root: Path | None = None) -> dict[str, list[str]]:
    """The shipped policy names per env id: every registered id (empty list if none), or just ``env_id``.

    Names are the aliases that resolve (``rl`` first) then the algorithms, sorted.
    An ``env_id`` that is neither registered nor shipped raises ConfigError.
    """
    root = _root(root)
    index = read_index(root)
    found = sorted(p.name for p in root.iterdir() if p.is_dir()) if root.is_dir() else []
    envs = list(ENV_IDS) + [e for e in found if e not in ENV_IDS]
    if env_id is not None:
        if env_id not in envs:
            raise ConfigError(f"env {env_id!r} is unknown; shipped policies are for {', '.join(envs)}")
        envs = [env_id]
    table = {}
    for env in envs:
        algos = sorted({p.parent.name for pattern in (MODEL, TORCH_MODEL)
                        for p in (root / env).glob(f"*/{pattern}")})
        aliases = [a for a in ALIASES if index.get(env, {}).get(a) in algos]
        table[env] = aliases + algos
    return table


def policy_dir(env_id: str, name: str, *, root: Path | None = None) -> Path:
    """The folder of policy ``name`` (``rl`` or an algorithm) for ``env_id``.

    An unknown env or name raises ConfigError listing the names shipped for that env.
    """
    root = _root(root)
    names = available(env_id, root=root)[env_id]
    if name in ALIASES:
        algo = read_index(root).get(env_id, {}).get(name)
        if algo is None:
            raise ConfigError(f"pretrained:{name}: {root / 'index.yml'} names no {name!r} policy for "
                              f"{env_id}; {_shipped(env_id, names)}")
        if algo not in names:
            raise ConfigError(f"pretrained:{name}: the index names {algo!r} for {env_id} but no {algo} "
                              f"policy is shipped; {_shipped(env_id, names)}")
        name = algo
    if name not in names:
        raise ConfigError(f"pretrained:{name} is unknown for {env_id}; {_shipped(env_id, names)}")
    return root / env_id / name


def policy_algo(folder: Path) -> str:
    """The algorithm of a policy folder: ``algo`` in its ``args.yml``, else the folder's name."""
    import yaml  # the train extra

    args = Path(folder) / "args.yml"
    if args.is_file():
        try:
            record = yaml.safe_load(args.read_text())
        except yaml.YAMLError as exc:
            raise ConfigError(f"cannot read {args}: {exc}") from exc
        if isinstance(record, dict) and record.get("algo"):
            return str(record["algo"])
    return Path(folder).name


def _shipped(env_id: str, names: list[str]) -> str:
    if not names:
        return f"no policies are shipped for {env_id} yet"
    return f"available for {env_id}: {', '.join(names)}"


def _root(root: Path | None) -> Path:
    return Path(root) if root is not None else POLICIES
