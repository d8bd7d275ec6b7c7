"""The package's shape (docs/architecture.md): no import cycles, modules of a readable size,
and dependencies that point one way (cli -> verbs -> engine/reference -> specs -> errors)."""

from __future__ import annotations

import ast
import os

ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "rotcli")

# Which top-level parts of the package each part may import (itself always allowed).
ALLOWED = {
    "cli": None,  # the top: anything
    "conversion": {"engine", "reference", "frames", "specs", "errors", "io", "timebase", "rates"},
    "resampling": {"conversion", "engine", "reference", "frames", "specs", "errors", "io", "timebase", "rates"},
    "timebase": {"errors"},
    "frames": {"reference", "specs", "errors"},
    "engine": {"reference", "specs", "errors"},
    "reference": {"specs", "errors"},
    "specs": {"errors"},
    "errors": set(),
    "io": {"errors", "specs", "timebase"},
    "rates": {"conversion", "resampling", "engine", "reference", "frames", "specs", "errors", "timebase", "io"},
    "comparison": {"resampling", "conversion", "plot", "io", "engine", "reference", "specs", "errors", "timebase"},
    "plot": {"conversion", "skeleton", "reference", "specs", "errors", "io", "timebase"},  # plot --global
    "skeleton": {"conversion", "engine", "reference", "specs", "errors", "io", "timebase"},
    "clean": {"resampling", "conversion", "engine", "reference", "specs", "errors", "io", "timebase"},
    "datasets": {"errors", "io", "conversion", "resampling"},
    "guessing": {"rates", "comparison", "conversion", "resampling", "frames", "reference", "specs", "errors", "io",
                 "timebase", "engine"},  # runs convert_file / resample_file
}


def _modules():
    for dirpath, _, files in os.walk(ROOT):
        for f in files:
            if f.endswith(".py"):
                path = os.path.join(dirpath, f)
                rel = os.path.relpath(path, os.path.dirname(ROOT))[:-3].replace(os.sep, ".")
                if rel.endswith(".__init__"):
                    rel = rel[: -len(".__init__")]
                yield rel, path


def _imports(mod: str, path: str) -> set[str]:
    """rotcli modules imported anywhere in the file (function-level imports included)."""
    tree = ast.parse(open(path, encoding="utf-8").read())
    pkg = mod if path.endswith("__init__.py") else mod.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("rotcli"):
                out.add(target)
                for a in node.names:
                    out.add(f"{target}.{a.name}")
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("rotcli"))
    return out


def _graph():
    mods = dict(_modules())
    graph = {m: {t for t in _imports(m, p) if t in mods and t != m} for m, p in mods.items()}
    # importing rotcli.x.y runs rotcli.x's __init__, which is a dependency only if it imports
    return graph


def test_no_import_cycles():
    graph = _graph()
    state: dict = {}
    stack: list = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in graph[m]:
            if state.get(t) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(t):] + [t]))
            if t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m)


def _part(mod: str) -> str:
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_dependencies_point_one_way():
    bad = []
    for m, targets in _graph().items():
        part = _part(m)
        allowed = ALLOWED.get(part)
        if not part or allowed is None:
            continue
        for t in targets:
            tp = _part(t)
            if tp and tp != part and tp not in allowed:
                bad.append(f"{m} imports {t}")
    assert not bad, bad


def test_modules_stay_readable():
    big = {m: n for m, p in _modules() if (n := sum(1 for _ in open(p, encoding="utf-8"))) > 500}
    assert not big, f"modules over 500 lines: {big}"


MAX_FUNCTION_LINES = 80
DOC = os.path.join(os.path.dirname(ROOT), "docs", "architecture.md")


def test_functions_stay_readable():
    """No function over MAX_FUNCTION_LINES lines (docstring included) unless docs/architecture.md
    lists it (`rotcli/path.py:function`) with the reason it stays long."""
    doc = open(DOC, encoding="utf-8").read()
    long = []
    for mod, path in _modules():
        for node in ast.walk(ast.parse(open(path, encoding="utf-8").read())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                where = f"{os.path.relpath(path, os.path.dirname(ROOT))}:{node.name}".replace(os.sep, "/")
                if lines > MAX_FUNCTION_LINES and f"`{where}`" not in doc:
                    long.append(f"{where} ({lines} lines)")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines not listed in docs/architecture.md: {long}"


def test_datasets_call_the_library_not_the_cli():
    """rotcli/datasets/ runs the file-level functions with a job: no click, no rotcli.cli."""
    bad = []
    for mod, path in _modules():
        if _part(mod) != "datasets":
            continue
        tree = ast.parse(open(path, encoding="utf-8").read())
        names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and not n.level}
        bad += [f"{mod} imports {n}" for n in names if n == "click" or n.startswith("click.")]
        bad += [f"{mod} imports {t}" for t in _imports(mod, path) if t.startswith("rotcli.cli")]
    assert not bad, bad


def test_every_package_is_in_the_wheel():
    """pyproject lists the packages by hand: one left out installs without it (`pip install .`
    gave no rotcli.guessing, so `rotcli guess` failed for users while the editable install of
    the suite worked).  Planted bug: dropping "rotcli.guessing" from the list fails this."""
    import re

    with open(os.path.join(os.path.dirname(ROOT), "pyproject.toml"), encoding="utf-8") as f:
        text = f.read()
    listed = set(re.findall(r'"(rotcli(?:\.\w+)*)"', re.search(r"^packages = \[(.*?)\]", text, re.M | re.S).group(1)))
    on_disk = {"rotcli"} | {
        "rotcli." + os.path.relpath(d, ROOT).replace(os.sep, ".")
        for d, _, files in os.walk(ROOT) if "__init__.py" in files and d != ROOT and "__pycache__" not in d}
    assert on_disk - listed == set(), "add to [tool.setuptools] packages in pyproject.toml"
    assert listed - on_disk == {"rotcli.kernels"}  # kernels/ beside the package (package-dir)


def test_no_merge_conflict_markers():
    """A merge left `<<<<<<< HEAD` ... `>>>>>>> rates` in README.md, CHANGES.md and
    docs/architecture.md; the README's examples still ran.  Planted bug: one marker line in
    README.md fails this."""
    import re
    import subprocess

    top = os.path.dirname(ROOT)
    files = subprocess.run(["git", "ls-files", "*.md", "*.py", "*.cl", "*.h", "*.toml", ".ci/run"], cwd=top,
                           capture_output=True, text=True).stdout.split()
    marker = re.compile(r"^(<{7} |={7}$|>{7} )", re.M)
    bad = [f for f in files if os.path.isfile(os.path.join(top, f))
           and marker.search(open(os.path.join(top, f), encoding="utf-8", errors="replace").read())]
    assert bad == []


def test_no_private_name_is_imported_across_packages():
    """Issue 23: a module imports only public names from another part of the package (the
    private ones may change without notice).  Planted bug: resampling importing
    conversion.tables._position_plan again fails this."""
    bad = []
    for mod, path in _modules():
        tree = ast.parse(open(path, encoding="utf-8").read())
        part = mod.split(".")[1] if "." in mod else ""
        parts = mod.split(".")
        package = parts if path.endswith("__init__.py") else parts[:-1]
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level >= 1:
                target = package[: len(package) - node.level + 1] + (node.module.split(".") if node.module else [])
                other = target[1] if len(target) > 1 else ""
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__") and other != part:
                        bad.append(f"{mod}: {'.'.join(target)}.{alias.name}")
    assert bad == []


def test_help_imports_no_numerics():
    """`rotcli --help` and each command's --help import no numpy, pyarrow, pyopencl or pandas
    (the merge of issue 24's plot changes brought numpy in at start-up through cli/plot.py).
    Planted bug: cli/plot.py importing conversion.arrays at the top fails this."""
    import subprocess
    import sys

    code = ("import sys; from rotcli.cli.main import cli\n"
            "for args in (['--help'], ['plot', '--help'], ['convert', '--help'], ['compare', '--help']):\n"
            "    cli.main(args, prog_name='rotcli', standalone_mode=False)\n"
            "print(sorted({'numpy', 'pyarrow', 'pyopencl', 'pandas'} & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=os.path.dirname(ROOT), env={**os.environ, "PYTHONPATH": os.path.dirname(ROOT)})
    assert out.stdout.strip().splitlines()[-1] == "[]"


# Issue 23: imports sit at the top of modules.  A rotcli import inside a function is allowed
# only where the importer's common paths (`rotcli --help`, the 100-row convert, resample of a
# Parquet file, info, ...) do not load the target: it stays lazy so that they stay fast.  Each
# `importer -> target` pair is listed under its reason (docs/architecture.md, "Imports").
LAZY_IMPORTS = {
    "the CLI's boundary: a command imports the library when it runs, so `rotcli --help` and each "
    "command's --help load no numpy (test_help_imports_no_numerics)": {
        "rotcli.cli.clean_options -> rotcli.clean.options", "rotcli.cli.compare -> rotcli.comparison.files",
        "rotcli.cli.compare -> rotcli.comparison.reading", "rotcli.cli.compare -> rotcli.comparison.report",
        "rotcli.cli.convert -> rotcli.conversion.files", "rotcli.cli.datasets -> rotcli.datasets.driver",
        "rotcli.cli.datasets -> rotcli.datasets.inputs", "rotcli.cli.devices -> rotcli.conversion.arrays",
        "rotcli.cli.devices -> rotcli.engine.device", "rotcli.cli.devices -> rotcli.engine.prebuild",
        "rotcli.cli.guess -> rotcli.guessing.files", "rotcli.cli.guess -> rotcli.guessing.report",
        "rotcli.cli.info -> rotcli.io", "rotcli.cli.info -> rotcli.io.inspect",
        "rotcli.cli.info -> rotcli.skeleton.options", "rotcli.cli.integrate -> rotcli.rates.integrate_file",
        "rotcli.cli.io_options -> rotcli.io", "rotcli.cli.main -> rotcli.cli.fields",
        "rotcli.cli.mean -> rotcli.clean.meanfile", "rotcli.cli.options -> rotcli.conversion.arrays",
        "rotcli.cli.options -> rotcli.io.columns", "rotcli.cli.options -> rotcli.specs",
        "rotcli.cli.plot -> rotcli.plot.files", "rotcli.cli.resample -> rotcli.resampling.files",
        "rotcli.cli.skeleton_options -> rotcli.skeleton.options",
    },
    "OpenCL: pyopencl, the contexts and the kernels load only when a device runs the job (the "
    "small-job rule runs a 100-row file in NumPy)": {
        "rotcli.clean.means -> rotcli.engine.clean", "rotcli.comparison.api -> rotcli.engine.compare",
        "rotcli.conversion.arrays -> rotcli.engine.convert", "rotcli.conversion.arrays -> rotcli.engine.program",
        "rotcli.conversion.scratch -> rotcli.engine.convert", "rotcli.engine.backend -> rotcli.engine.context",
        "rotcli.engine.backend -> rotcli.engine.device", "rotcli.rates.samples -> rotcli.engine.rates",
        "rotcli.resampling.arrays -> rotcli.engine.resample", "rotcli.skeleton.kinematics -> rotcli.engine.fk",
    },
    "matplotlib: only compare's --plot draws": {
        "rotcli.comparison.files -> rotcli.plot.errors", "rotcli.comparison.report -> rotcli.plot.errors",
    },
    "an option's own stage, loaded only when the option is given (--angvel/--angacc, the clean "
    "options, --axes/--pre/--post/--invert, --unwrap, positions, plot's angular speed)": {
        "rotcli.clean.options -> rotcli.clean.files", "rotcli.conversion.files -> rotcli.frames",
        "rotcli.conversion.files -> rotcli.rates.files", "rotcli.conversion.files -> rotcli.rates.options",
        "rotcli.conversion.tables -> rotcli.reference.positions", "rotcli.conversion.tables -> rotcli.reference.unwrap",
        "rotcli.plot.series -> rotcli.reference.rates", "rotcli.resampling.files -> rotcli.rates.files",
        "rotcli.resampling.files -> rotcli.rates.resampled", "rotcli.skeleton.kinematics -> rotcli.reference.unwrap",
    },
    "a format's own modules, loaded only for that format or path (BVH in and out, TUM/KITTI/EuRoC, "
    "text times, the parallel text writer, plot's read budget)": {
        "rotcli.io.inputs -> rotcli.io.bvh", "rotcli.io.inputs -> rotcli.io.poses",
        "rotcli.io.layouts -> rotcli.io.bvh_writer", "rotcli.io.layouts -> rotcli.io.poses",
        "rotcli.io.timecols -> rotcli.io.timetext", "rotcli.io.writer -> rotcli.io.textpieces",
        "rotcli.plot.data -> rotcli.io.budget", "rotcli.resampling.scan -> rotcli.io.timetext",
        "rotcli.resampling.streaming -> rotcli.io.timetext", "rotcli.skeleton.files -> rotcli.io.bvh_writer",
        "rotcli.skeleton.files -> rotcli.io.timecols", "rotcli.skeleton.files -> rotcli.skeleton.writing",
        "rotcli.skeleton.hierarchy -> rotcli.skeleton.writing", "rotcli.skeleton.tables -> rotcli.io.bvh_writer",
    },
    "skeletons: `rotcli info` and BVH reading use the hierarchy without the conversion stack; "
    "the --skeleton and --global runs' stages load when asked for": {
        "rotcli.skeleton.kinematics -> rotcli.conversion.arrays", "rotcli.skeleton.kinematics -> rotcli.conversion.tables",
        "rotcli.skeleton.tables -> rotcli.conversion.tables", "rotcli.skeleton.options -> rotcli.skeleton.files",
        "rotcli.skeleton.options -> rotcli.skeleton.sources",
    },
}


def _function_level_imports():
    """`importer -> target` for every rotcli import inside a function, and the numpy ones."""
    pairs, numpy, mods = set(), set(), dict(_modules())
    for mod, path in mods.items():
        pkg = mod if path.endswith("__init__.py") else mod.rsplit(".", 1)[0]
        tree = ast.parse(open(path, encoding="utf-8").read())
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, ast.ImportFrom):
                    if node.level:
                        base = pkg.split(".")
                        target = ".".join(base[: len(base) - node.level + 1] + ([node.module] if node.module else []))
                    else:
                        target = node.module or ""
                    if target.split(".")[0] == "numpy":
                        numpy.add(mod)
                    if not target.startswith("rotcli"):
                        continue
                    for a in node.names:
                        sub = f"{target}.{a.name}"
                        pairs.add(f"{mod} -> {sub if sub in mods else target}")
                elif isinstance(node, ast.Import):
                    for a in node.names:
                        if a.name.startswith("rotcli"):
                            pairs.add(f"{mod} -> {a.name}")
                        if a.name.split(".")[0] == "numpy":
                            numpy.add(mod)
    return pairs, numpy


def test_imports_sit_at_module_top():
    """Issue 23: a rotcli import inside a function must be in LAZY_IMPORTS with its reason, and
    numpy is imported at module top outside rotcli/cli/ (the --help path).  Planted bug: moving
    `from .arrays import open_converter` in conversion/files.py back into convert_file fails this."""
    pairs, numpy = _function_level_imports()
    allowed = set().union(*LAZY_IMPORTS.values())
    assert sorted(pairs - allowed) == [], "import at module top, or add the pair to LAZY_IMPORTS with its reason"
    assert sorted(m for m in numpy if _part(m) != "cli") == []
