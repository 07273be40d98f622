"""Which tests the oldest-versions environment runs: the rule of docs/testing.md ("What the
oldest versions run"), applied at collection (``conftest.py`` marks them ``oldest``).

That environment differs from the suite's in the libraries' versions only, so it runs what
those versions can break, and nothing twice:

1. the test modules whose subject is a versioned library's API (:data:`API_MODULES`, each with
   the library it checks): their tests that are not slow and not parametrized by scenarios;
2. in those of them that check a library per plant (:data:`PER_KIND_MODULES`: numba's
   compiled loops, rclpy's lockstep nodes, the params readers), the tests
   parametrized by shipped scenarios once per plant kind among their parameters: for the
   scenario of :func:`cover` of that kind where they have it (the fewest scenarios that
   between them take every plant kind and every kernel module a scenario's parts import),
   else their first of that kind;
3. nothing else (the behaviour the other tests check is the suite's, on the current versions).
"""
from __future__ import annotations

import ast
import functools
import importlib.util
from importlib.metadata import entry_points
from pathlib import Path

import yaml

CONFIG = Path(__file__).resolve().parents[1] / "config"

#: test modules that check a versioned library's API as such: the library, what of it
API_MODULES = {
    "test_params.py": "the params readers (typing, PyYAML): schemas, types, errors",
    "test_config.py": "the params readers: every shipped scenario read and validated",
    "test_urdf_model.py": "Pinocchio: URDF parsing, the chain's model and data",
    "test_puma_model.py": "Pinocchio: the PUMA's model from its DH URDF",
    "test_cdr.py": "rclpy's serialization and the message classes, against the compiled CDR",
    "test_plant_node.py": "rclpy: the plant node's parameters, topics and messages",
    "test_controller_node.py": "rclpy: the controller node's parameters and messages",
    "test_live_params.py": "rclpy: parameter services and callbacks (ros2 param set)",
    "test_managed_nodes.py": "lifecycle_msgs: the services ros2 lifecycle calls",
    "test_blocks.py": "numba: the shared blocks (RBF layer, fuzzy sets) compiled",
    "test_param_layout.py": "numba: every law's and plant's packed parameters",
    "test_inner_loop.py": "numba's cache and compile events (kernels.bind.load, "
                          "kernels.compiling), interpreted families",
    "test_compiled.py": "numba: the closed loops compiled, equal to the per-sample run",
    "test_lockstep_ros.py": "rclpy: the nodes in lockstep, equal to the offline run",
}

#: the API modules whose tests parametrized by shipped scenarios run once per plant kind (in
#: the others, a per-scenario test checks behaviour: the suite's)
PER_KIND_MODULES = {"test_compiled.py", "test_lockstep_ros.py", "test_config.py"}

#: the kind keys of a scenario's parts: (node, dotted key, entry-point group)
_PARTS = (("plant_sim", "plant.kind", "plants"), ("controller", "law.kind", "laws"),
          ("controller", "reference.kind", "references"))


def _get(flat: dict, dotted: str):
    for key in dotted.split("."):
        if not isinstance(flat, dict) or key not in flat:
            return None
        flat = flat[key]
    return flat


@functools.cache
def _kernel_modules(module: str) -> frozenset[str]:
    """The ``robotctl_ros.kernels`` modules a module imports (read, not imported)."""
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        return frozenset()
    found = set()
    for node in ast.walk(ast.parse(Path(spec.origin).read_bytes())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                "robotctl_ros.kernels"):
            found |= ({f"{node.module}.{a.name}" for a in node.names}
                      if node.module == "robotctl_ros.kernels" else {node.module})
    return frozenset(found)


@functools.cache
def _points(group: str) -> dict[str, str]:
    """The classes declared in an entry-point group of robotctl_ros, by kind (module:Class)."""
    return {e.name: e.value for e in entry_points(group=f"robotctl_ros.{group}")}


@functools.cache
def features(path: Path) -> frozenset[str]:
    """What a scenario exercises: its plant kind, and the kernel modules its plant's, law's,
    reference's and observer's modules import."""
    nodes = yaml.safe_load(path.read_text())
    out = set()
    for node, key, group in _PARTS + (("observer", "kind", "observers"),):
        if node not in nodes:
            continue
        flat = nodes[node].get("ros__parameters", {})
        kind = _get(flat, key) or (group == "observers" and "flexible_link")
        points = _points(group)
        if kind in points:
            out |= _kernel_modules(points[kind].partition(":")[0])
        if group == "plants":
            out.add(f"plant kind {kind}")
    return frozenset(out)


@functools.cache
def cover() -> frozenset[str]:
    """The shipped scenarios (stems) the oldest versions run: greedily, the one adding the most
    features not yet taken, until every feature of every scenario is taken."""
    todo = {p.stem: features(p) for p in sorted(CONFIG.glob("*.yaml"))}
    needed = set().union(*todo.values())
    chosen: set[str] = set()
    while needed:
        best = max(sorted(todo), key=lambda s: len(todo[s] & needed))
        chosen.add(best)
        needed -= todo.pop(best)
    return frozenset(chosen)


@functools.cache
def _stems() -> frozenset[str]:
    return frozenset(p.stem for p in CONFIG.glob("*.yaml"))


def _scenario_params(item) -> set[str]:
    """The shipped scenarios a test item is parametrized by (a stem, a file name or a path)."""
    callspec = getattr(item, "callspec", None)
    if callspec is None:
        return set()
    stems = _stems()
    out = set()
    for value in callspec.params.values():
        for v in (value if isinstance(value, tuple | list) else (value,)):
            stem = Path(v).stem if isinstance(v, str | Path) else None
            if stem in stems:
                out.add(stem)
    return out


def _kind(stem: str) -> str:
    return next(f for f in features(CONFIG / f"{stem}.yaml") if f.startswith("plant kind"))


def select(items) -> list:
    """The rule: the items the oldest-versions environment runs. In the modules of
    :data:`API_MODULES`, the tests not parametrized by shipped scenarios and not slow; in
    those of :data:`PER_KIND_MODULES`, a test parametrized by shipped scenarios once per plant
    kind among its parameters: for the :func:`cover` scenario of that kind if it has one, else
    for its first (so every kernel family compiles, every plant kind runs in lockstep once)."""
    chosen, groups = [], {}
    for item in items:
        module = Path(str(item.fspath)).name
        if module not in API_MODULES:
            continue
        shipped = _scenario_params(item)
        if not shipped:
            if not item.get_closest_marker("slow"):
                chosen.append(item)
            continue
        if module not in PER_KIND_MODULES:
            continue
        for stem in sorted(shipped):
            groups.setdefault((module, item.originalname, _kind(stem)), []).append((stem, item))
    for members in groups.values():
        covered = [item for stem, item in members if stem in cover()]
        chosen.append(covered[0] if covered else members[0][1])
    return list({id(item): item for item in chosen}.values())
