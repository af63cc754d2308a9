"""The house's layers: every import inside phocp/ (at module level and inside functions,
relative ones resolved) points down the layer order of ARCHITECTURE.md, or is one of the
few conveniences named there that forward a user's call upward; none forms a circle; no
function is longer than 150 lines."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "phocp"

# The layers, lowest first (ARCHITECTURE.md), each a folder of phocp/; within a layer the
# modules in import order too: a module imports only those before it.
LAYERS = [
    ("maths", ["maths.lie", "maths.inertia", "maths"]),
    ("aero", ["aero.surface", "aero.coefficients", "aero.atmosphere", "aero.inflow", "aero.strips", "aero"]),
    ("model", ["model.profiles", "model.joints", "model.drives", "model.tree", "model"]),
    ("system", ["system.compile", "system.assemble", "system"]),
    ("results", ["results.flight", "results.result", "results.split", "results"]),
    ("simulation", ["simulation.simulate", "simulation"]),
    ("ocp", ["ocp.collocation", "ocp.problem", "ocp.handover", "ocp.signals", "ocp.context", "ocp.scaling",
             "ocp.nlp", "ocp.solution", "ocp.transcription", "ocp.refine", "ocp.stagewise", "ocp.mpc", "ocp.outcome", "ocp"]),
    ("stability", ["stability.floquet", "stability.lqr", "stability.linear_mpc", "stability"]),
    ("outputs", ["outputs.viz", "outputs.viewer", "outputs.urdf", "outputs.report", "outputs.sweep",
                 "outputs.cli", "outputs"]),
]
# Conveniences a user calls on a lower object that forward to an upper layer, imported
# inside the one function that forwards (ARCHITECTURE.md, "Conveniences"):
# (module, function, the module it forwards to).
FORWARDS = {
    ("model.tree", "to_urdf", "outputs.urdf"),
    ("results.result", "plot", "outputs.viz"), ("results.result", "plot_kinds", "outputs.viz"),
    ("results.result", "show", "outputs.viewer"),
    ("ocp.problem", "transcribe", "ocp.transcription"), ("ocp.problem", "solve", "ocp.transcription"),
}
ORDER = {m: k for k, m in enumerate(m for _, mods in LAYERS for m in mods)}
LONGEST = 150


def _module(path: Path, root: Path = PACKAGE) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = [p for p in rel.parts if p != "__init__"]
    return ".".join(parts)


def _imports(path: Path, root: Path = PACKAGE):
    """(function or None, imported phocp module) of every import in the file."""
    tree = ast.parse(path.read_text())
    me = _module(path, root)
    package = me.split(".")[:-1] if path.name != "__init__.py" else me.split(".") if me else []

    def visit(node, function):
        for child in ast.iter_child_nodes(node):
            inner = child.name if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) else function
            if isinstance(child, ast.ImportFrom):
                base = package[:len(package) - child.level + 1] if child.level else []
                mod = ".".join(base + (child.module.split(".") if child.module else []))
                if child.level == 0:
                    if not mod.startswith("phocp"):
                        continue
                    mod = mod[len("phocp."):] if mod != "phocp" else ""
                for alias in child.names:    # "from . import lie" imports the module lie
                    name = f"{mod}.{alias.name}".lstrip(".")
                    yield inner, name if name in ORDER else mod
            elif isinstance(child, ast.Import):
                for alias in child.names:
                    if alias.name.startswith("phocp"):
                        yield inner, alias.name[len("phocp."):] if alias.name != "phocp" else ""
            yield from visit(child, inner)

    yield from visit(tree, None)


def _modules():
    return {_module(p): p for p in PACKAGE.rglob("*.py") if _module(p) not in ("", "_checkout")}


def test_every_module_has_a_layer():
    assert set(_modules()) == set(ORDER), f"not in LAYERS: {sorted(set(_modules()) - set(ORDER))}; " \
                                          f"no such module: {sorted(set(ORDER) - set(_modules()))}"
    astray = [m for folder, mods in LAYERS for m in mods if m.split(".")[0] != folder]
    assert not astray, f"modules outside their layer's folder: {astray}"


def test_imports_point_down_the_layers():
    upward = []
    for me, path in _modules().items():
        for function, mod in _imports(path):
            if mod in ("", "_checkout", "problems") or mod == me:  # the package (its version), the
                continue                                             # problem scripts (cli runs them), itself
            assert mod in ORDER, f"{me} imports {mod!r}, which is no phocp module"
            if ORDER[mod] > ORDER[me] and (me, function, mod) not in FORWARDS:
                upward.append(f"{me}{'.' + function if function else ''} imports {mod}")
    assert not upward, "imports pointing up the layers (or a forwarding not in FORWARDS):\n" + "\n".join(upward)


def test_the_layer_check_sees_an_upward_import(tmp_path):
    """The check is not vacuous: an import of viz inside a maths function, relative or
    absolute, is seen as such."""
    fake = tmp_path / "maths" / "lie.py"
    fake.parent.mkdir()
    fake.write_text("def f():\n    from ..outputs.viz import plot_result\n    import phocp.ocp.problem\n"
                    "from . import inertia\n")
    assert list(_imports(fake, tmp_path)) == [("f", "outputs.viz"), ("f", "ocp.problem"),
                                              (None, "maths.inertia")]


def test_no_function_is_longer_than_150_lines():
    long = []
    for me, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > LONGEST:
                    long.append(f"{me}.{node.name}: {n} lines")
    assert not long, f"functions over {LONGEST} lines: {long}"
