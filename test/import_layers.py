"""Reads the package's imports (every import statement, lazy ones inside functions too) as a module graph.

The layers of DESIGN.md, bottom up: core <- envs, policies <- api, gym, evaluate, bag <- nodes <- experiments.
A module may import its own sub-package, any lower layer, or another sub-package of its own layer; the
package's __init__ (the public API) is of the api layer, improper_ros.cli (the `improper-ros` command) of
experiments. No module graph may have a cycle, inside a layer or across.
"""

from __future__ import annotations

import ast
from pathlib import Path

LAYERS = {"core": 0, "envs": 1, "policies": 1, "api": 2, "gym": 2, "evaluate": 2, "bag": 2, "nodes": 3,
          "experiments": 4}
TOP_LEVEL = {"improper_ros": "api", "improper_ros.cli": "experiments"}


def module_names(root: Path) -> dict[str, Path]:
    """Module name -> file, for every .py file under the package folder `root`."""
    names = {}
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root.parent).with_suffix("").parts
        names[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return names


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the package modules it imports (a `from package import name` that is a module counts as it)."""
    modules = module_names(root)
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    targets.add(sub if sub in modules else node.module)
        graph[name] = {t for t in targets if t in modules and t != name}
    return graph


def layer_of(module: str) -> str:
    if module in TOP_LEVEL:
        return TOP_LEVEL[module]
    return module.split(".")[1]


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """'a -> b (layer x imports layer y)' for every import that goes up the layers."""
    found = []
    for module, targets in sorted(graph.items()):
        mine = layer_of(module)
        for target in sorted(targets):
            theirs = layer_of(target)
            if LAYERS[theirs] > LAYERS[mine]:
                found.append(f"{module} -> {target} ({mine} imports {theirs}, a higher layer)")
    return found


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found
