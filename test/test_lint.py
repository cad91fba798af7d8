"""
Code style: ament_flake8 and ament_pep257 over the package, as ROS ament_python templates do.

The checked paths are listed explicitly (the repository root also holds .venv/, build/,
install/ and log/), and the linters run from an empty directory so their directory walk
stays small.
"""

from __future__ import annotations

import os

from afr_testing import REPO_ROOT
import pytest

CHECKED = ['adaptive_friction_ros', 'sim_plant', 'test', 'bench', 'setup.py']


def _paths() -> list[str]:
    missing = [p for p in CHECKED if not (REPO_ROOT / p).exists()]
    assert not missing, f'checked paths missing: {missing}'   # a rename must not hide code
    return [str(REPO_ROOT / p) for p in CHECKED]


@pytest.mark.linter
@pytest.mark.flake8
def test_flake8(tmp_path, monkeypatch):
    from ament_flake8.main import main_with_errors
    monkeypatch.chdir(tmp_path)
    rc, errors = main_with_errors(argv=_paths())
    assert rc == 0, 'Found %d code style errors / warnings:\n' % len(errors) + \
        '\n'.join(errors)


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(tmp_path, monkeypatch, capsys, caplog):
    from ament_pep257.main import main
    monkeypatch.chdir(tmp_path)
    rc = main(argv=_paths())
    caplog.clear()  # pydocstyle logs every checked file at INFO level
    captured = capsys.readouterr()
    errors = [ln for ln in captured.err.splitlines() if ln.strip()]
    assert rc == 0, 'Found code style errors / warnings:\n' + '\n'.join(errors)


def test_lint_paths_exist():
    assert os.path.isdir(REPO_ROOT / 'adaptive_friction_ros')
