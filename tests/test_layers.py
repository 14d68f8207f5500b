"""skygrip_agents is layered, and its imports run one way down (read from the source with ast).

The layers, bottom up (a module may import its own layer and the layers below it):

    common -> control -> perception -> expert -> mission -> evaluation -> learning
           -> registry, plots, outputs -> cli

``common`` holds what every layer uses (the agent protocol, the settings pattern, validators,
the ``K=V`` parser, the seed blocks, atomic files, command-line helpers); ``control`` the
vehicle's control (no gymnasium, no torch); ``evaluation`` plays agent objects and knows no
agent names, so ``learning`` (checkpoint selection, DAgger) may use it; the registry turns
``--agent`` specs into agents and may import learning's loaders. The package's own
``__init__`` is its face and may import every layer; nothing inside the package imports the
face or ``cli``. There is no function-local import of the package's own modules (a lazy
import of a heavy optional package, torch, stable-baselines3, minari, ..., stays lazy), and
benchmarks, scripts and tests import public names only: ``skygrip_agents`` or one of its
subpackages, never ``cli``, each name one of the package's ``__all__``.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "skygrip_agents"
LAYERS = ["common", "control", "perception", "expert", "mission", "evaluation", "learning",
          "registry|plots|outputs|reports", "cli"]
RANK = {name: rank for rank, group in enumerate(LAYERS) for name in group.split("|")}
#: What a function may import lazily: heavy or optional packages, the stdlib's importlib.
LAZY_OK = {"torch", "stable_baselines3", "sb3_contrib", "minari", "yaml", "tqdm", "matplotlib", "imageio",
           "tensorboard", "importlib"}


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py"))


def _layer_of(path: Path) -> str | None:
    """The layer of a module of the package (None: the package's own __init__)."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    if parts == ("__init__",):
        return None
    return parts[0]


def _imports(tree: ast.AST) -> list[tuple[ast.AST, str, bool]]:
    """(node, imported module, inside a function) for every import of the tree."""
    found = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                found.extend((child, alias.name, in_function) for alias in child.names)
            elif isinstance(child, ast.ImportFrom) and child.module and child.level == 0:
                # "from skygrip_agents import x" may name a subpackage x
                found.append((child, child.module, in_function))
                if child.module == "skygrip_agents":
                    found.extend((child, f"skygrip_agents.{alias.name}", in_function) for alias in child.names
                                 if (PACKAGE / alias.name).is_dir() or (PACKAGE / f"{alias.name}.py").is_file())
            visit(child, inner)

    visit(tree, False)
    return found


def layer_violations(path: Path, source: str) -> list[str]:
    """What in ``source`` (the module at ``path``) breaks the layer rules, one line each."""
    layer = _layer_of(path)
    problems = []
    for node, module, in_function in _imports(ast.parse(source)):
        where = f"{path.relative_to(ROOT)}:{node.lineno}"
        top = module.split(".")[0]
        if top != "skygrip_agents":
            if in_function and top not in LAZY_OK and not top.startswith("_"):
                problems.append(f"{where}: function-local import of {module} (import it at the top)")
            continue
        if in_function:
            problems.append(f"{where}: function-local import of {module} (a hidden cycle?)")
        parts = module.split(".")
        if len(parts) == 1:
            if layer is not None:
                problems.append(f"{where}: imports the package's face skygrip_agents (import the layer itself)")
            continue
        target = parts[1]
        if target not in RANK:
            problems.append(f"{where}: {module} is in no layer")
        elif layer is not None and RANK[target] > RANK[layer]:
            problems.append(f"{where}: {layer} imports {module}, a higher layer ({target})")
    return problems


def test_every_layer_is_a_module_or_subpackage_of_the_package():
    found = {p.name if p.is_dir() else p.stem for p in PACKAGE.iterdir()
             if (p.is_dir() and (p / "__init__.py").is_file()) or (p.suffix == ".py" and p.stem != "__init__")}
    assert found == set(RANK), found ^ set(RANK)


def test_imports_run_one_way_down():
    problems = [line for path in _modules() for line in layer_violations(path, path.read_text())]
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("line, why", [
    ("from skygrip_agents.learning import SB3Agent", "higher layer"),
    ("from skygrip_agents.cli.evaluate import main", "higher layer"),
    ("import skygrip_agents", "face"),
    ("def f():\n    from skygrip_agents.common import Settings", "function-local"),
    ("def f():\n    import numpy", "function-local import of numpy"),
])
def test_one_forbidden_import_fails_the_rule(line, why):
    """Added to the expert's agent module, each line is reported (the rule can fail)."""
    path = PACKAGE / "expert" / "agent.py"
    problems = layer_violations(path, path.read_text() + "\n" + line + "\n")
    assert problems and why in problems[-1], problems


def _public_names(module: str) -> set[str]:
    return set(importlib.import_module(module).__all__)


def test_benchmarks_scripts_and_tests_import_public_names_only():
    """``skygrip_agents`` or a subpackage of it, never cli, and only the names in its __all__."""
    problems = []
    files = [*(ROOT / "benchmarks").glob("*.py"), *(ROOT / "scripts").glob("*.py"), *(ROOT / "tests").glob("*.py"),
             ROOT / "evaluate.py", ROOT / "train.py"]
    for path in files:
        if path.name == "test_layers.py":
            continue
        for node, module, _ in _imports(ast.parse(path.read_text())):
            if module.split(".")[0] != "skygrip_agents":
                continue
            where = f"{path.relative_to(ROOT)}:{node.lineno}"
            if path.parent == ROOT and module.startswith("skygrip_agents.cli."):
                continue  # the two root shims run the command lines
            folder = PACKAGE.joinpath(*module.split(".")[1:])
            if module.split(".")[1:2] == ["cli"]:
                problems.append(f"{where}: imports {module} (cli is the top: use skygrip_agents.common)")
            elif module != "skygrip_agents" and not (folder / "__init__.py").is_file():
                problems.append(f"{where}: imports the module {module} (import its package's public names)")
            elif isinstance(node, ast.ImportFrom) and node.module == module:
                public = _public_names(module)
                hidden = [a.name for a in node.names if a.name not in public and not (folder / a.name).is_dir()]
                if hidden:
                    problems.append(f"{where}: {', '.join(hidden)} not in {module}.__all__")
    assert not problems, "\n".join(problems)


def test_no_module_is_over_400_lines_but_the_numba_kernels():
    long = [f"{p.relative_to(ROOT)}: {n}" for p in [*_modules(), *(ROOT / "skygrip_env").glob("*.py")]
            if (n := len(p.read_text().splitlines())) > 400 and p.name != "mppi_kernels.py"]
    assert not long, long
