"""The mutation report's reading of the reviews and of mutmut's names."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
spec = importlib.util.spec_from_file_location('mutation_report', HERE / 'report.py')
report = importlib.util.module_from_spec(spec)
spec.loader.exec_module(report)


def test_module_of_functions_and_methods():
    assert report.module_of('adaptive_friction_ros.core.metrics.x_rms__mutmut_3') == \
        'adaptive_friction_ros.core.metrics'
    assert report.module_of('sim_plant.models.x\u01c1Plant\u01c1step__mutmut_12') == \
        'sim_plant.models'


def test_reviews_are_read_with_their_verdicts(tmp_path):
    (tmp_path / 'core.a.txt').write_text('# a comment\n\n'
                                         'pkg.a.x_f__mutmut_1  equivalent  same value either way\n'
                                         'pkg.a.x_g__mutmut_2 accepted needs a root-owned path\n')
    assert report.reviewed_mutants(tmp_path) == {
        'pkg.a.x_f__mutmut_1': ('equivalent', 'same value either way'),
        'pkg.a.x_g__mutmut_2': ('accepted', 'needs a root-owned path')}


@pytest.mark.parametrize('line, message', [
    ('pkg.a.x_f__mutmut_1  fine  because', r'core\.a\.txt:1: expected "name  '
                                           r'equivalent\|accepted  why"'),
    ('pkg.a.x_f__mutmut_1  equivalent', r'core\.a\.txt:1: expected'),
])
def test_a_bad_review_line_is_an_error(tmp_path, line, message):
    (tmp_path / 'core.a.txt').write_text(line + '\n')
    with pytest.raises(report.ReviewError, match=message):
        report.reviewed_mutants(tmp_path)


def test_a_mutant_reviewed_twice_is_an_error(tmp_path):
    (tmp_path / 'core.a.txt').write_text('pkg.a.x_f__mutmut_1  equivalent  one\n')
    (tmp_path / 'core.b.txt').write_text('pkg.a.x_f__mutmut_1  accepted  two\n')
    with pytest.raises(report.ReviewError, match=r'core\.b\.txt:1: pkg\.a\.x_f__mutmut_1 '
                                                 'reviewed twice'):
        report.reviewed_mutants(tmp_path)


def test_the_shipped_reviews_parse():
    reviews = report.reviewed_mutants()
    assert reviews and all(v in report.VERDICTS for v, _ in reviews.values())
