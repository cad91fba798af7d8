"""The README documents the real interface: every parameter, topic, executable, scenario."""

from __future__ import annotations

import re

from adaptive_friction_ros.core import params
from adaptive_friction_ros.core.scenarios import list_scenarios
from afr_testing import EXECUTABLES, REPO_ROOT
import pytest

README = (REPO_ROOT / 'README.md').read_text()


def _section_table(section: str) -> str:
    match = re.search(rf'\*\*{section}\*\*\n\n(\|.*?\n)\n', README, re.S)
    assert match, f'no parameter table for {section}'
    return match.group(1)


@pytest.mark.parametrize('section', sorted(params.SECTIONS))
def test_parameter_table_matches_the_declared_parameters(section):
    table = _section_table(section)
    documented = re.findall(r'^\| `([a-zA-Z_0-9]+)` \|', table, re.M)
    declared = [spec.name for spec in params.SECTIONS[section]]
    assert documented == declared


def test_topics_scenarios_and_commands_are_documented():
    for topic in ('/joint_states', '/reference', '/friction_estimate', '/effort_commands',
                  '/clock', '/plant/friction_truth', '/diagnostics'):
        assert f'`{topic}`' in README
    for name in list_scenarios():
        assert f'`{name}`' in README, name
    for exe in EXECUTABLES:
        assert exe in README
    assert 'make demo' in README and 'make test' in README
