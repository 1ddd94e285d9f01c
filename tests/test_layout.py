"""The floors of the code: imports only point down (``robots`` <- ``methods`` <- ``bench``), and
inside ``bench`` one way, ``judge`` <- ``sweep`` <- ``report`` <- ``perf`` <- ``cli``. Checked
on the source, function-level imports included."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: package -> the packages it must never import
FORBIDDEN = {
    "robots": ("methods", "bench"),
    "methods": ("bench",),
    "bench.judge": ("bench.sweep", "bench.report", "bench.perf", "bench.cli"),
    "bench.sweep": ("bench.report", "bench.perf", "bench.cli"),
    "bench.report": ("bench.perf", "bench.cli"),
    "bench.perf": ("bench.cli",),
}


def _imported_modules(path: Path) -> set[str]:
    modules = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            modules.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            modules.add(node.module)
            modules.update(f"{node.module}.{alias.name}" for alias in node.names)
    return modules


def _inside(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_imports_point_one_way(package):
    folder = ROOT / package.replace(".", "/")
    files = sorted(folder.rglob("*.py"))
    assert files, f"no sources under {folder}"
    offending = [f"{path.relative_to(ROOT)} imports {module}"
                 for path in files for module in sorted(_imported_modules(path))
                 if any(_inside(module, forbidden) for forbidden in FORBIDDEN[package])]
    assert not offending, "\n".join(offending)


def test_every_bench_module_is_in_a_role_package():
    loose = sorted(path.name for path in (ROOT / "bench").glob("*.py"))
    assert loose == ["__init__.py", "__main__.py", "cli.py", "errors.py"]


def test_the_public_names_stay():
    import bench

    assert callable(bench.judge) and callable(bench.lower_bound)
    assert bench.Verdict.__name__ == "Verdict"
