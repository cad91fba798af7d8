"""
The documentation in docs/ and the README describe the real interface, and stand alone.

docs/PARAMETERS.md is generated from the ParamSpec tables (``make docs-params``) and must
equal what the code renders; docs/CONTRACTS.md names every topic, service, executable,
scenario and metrics.json key; nothing in the repository points outside it.
"""

from __future__ import annotations

import re
import subprocess

from adaptive_friction_ros import paramdoc
from adaptive_friction_ros.core.metrics import compute_metrics
from adaptive_friction_ros.core.params import SECTIONS
from adaptive_friction_ros.core.scenarios import list_scenarios, load_scenario
from adaptive_friction_ros.core.topics import TOPIC_TYPES
from adaptive_friction_ros.simulator import simulate
from afr_testing import EXECUTABLES, REPO_ROOT

DOCS = REPO_ROOT / 'docs'
CONTRACTS = (DOCS / 'CONTRACTS.md').read_text()
README = (REPO_ROOT / 'README.md').read_text()


def test_parameters_page_is_generated_from_the_code():
    page = (DOCS / 'PARAMETERS.md').read_text()
    assert page == paramdoc.render(), 'docs/PARAMETERS.md is stale: run make docs-params'
    for section, specs in SECTIONS.items():
        table = page.split(f'## {section}\n', 1)[1].split('\n## ', 1)[0]
        assert re.findall(r'^\| `(\w+)` \|', table, re.M) == [s.name for s in specs]


def test_contracts_name_the_interface():
    for topic in TOPIC_TYPES:
        assert f'`{topic}`' in CONTRACTS, topic
    for service in ('controller/enable_compensation', 'estimator/reset', 'plant/start'):
        assert f'`{service}`' in CONTRACTS, service
    for exe in EXECUTABLES:
        assert f'`{exe}`' in CONTRACTS, exe
    for name in list_scenarios():
        assert f'`{name}`' in CONTRACTS, name
    for word in ('autostart', 'max_steps', 'TRANSIENT_LOCAL', '--namespace', 'use_sim_time'):
        assert word in CONTRACTS, word
    metrics = compute_metrics(simulate(load_scenario('fig3a', duration=0.1)),
                              source='offline', mode='offline',
                              timing={'control_rate_hz': 1.0})
    keys = set(metrics) | set(metrics['timing'])
    for key in keys:
        assert f'`{key}`' in CONTRACTS, key


def test_readme_points_to_the_docs():
    for page in ('docs/CONTRACTS.md', 'docs/PARAMETERS.md', 'docs/EQUATIONS.md',
                 'docs/ARCHITECTURE.md'):
        assert page in README, page
        assert (REPO_ROOT / page).is_file(), page
    for name in list_scenarios():
        assert f'`{name}`' in README, name
    assert 'make demo' in README and 'make test' in README


def test_nothing_points_outside_the_repository():
    tracked = subprocess.run(['git', 'ls-files'], cwd=REPO_ROOT, capture_output=True,
                             text=True, check=True).stdout.split()
    offenders = []
    for rel in tracked:
        path = REPO_ROOT / rel
        if path.suffix not in ('.py', '.md', '.yaml', '.cfg', '.xml', '') or not path.is_file():
            continue
        text = path.read_text(errors='replace')
        if '../shared' in text or re.search(r'(?<![/\w])DESIGN\.md', text):
            offenders.append(rel)
    offenders = [o for o in offenders if o != 'test/test_docs.py']
    assert not offenders, offenders
