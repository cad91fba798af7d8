"""
docs/PARAMETERS.md, generated from the ParamSpec tables (``make docs-params``).

``python -m adaptive_friction_ros.paramdoc [FILE]`` writes the page (default: print it); a
test compares the committed page with :func:`render`, so the documentation cannot drift
from the parameters the nodes declare.
"""

from __future__ import annotations

from pathlib import Path
import sys

from adaptive_friction_ros.core.params import LOOP_SECTIONS, SECTIONS
from adaptive_friction_ros.core.paramspec import ParamSpec

__all__ = ['render', 'main']

_INTRO = """\
# Parameters

_Generated from `adaptive_friction_ros/core/params.py` by `make docs-params`; a test fails
when this page and the code disagree._

Every node declares exactly these parameters, with their description and range as ROS
parameter descriptors (`ros2 param describe`), and refuses any other (`-p` or a params file:
one line `error: ...`, exit code 2).  The same names are the keys of the scenario files
(`config/scenarios/*.yaml`, node sections `/**/plant:` ...) and of `simulate --set
node.param=value`.  Per-joint parameters are arrays in `joints` order; a single value is used
for every joint.  Read-only parameters are fixed for the life of a node; every other one can
be changed at run time (`ros2 param set`): the whole section is checked again (ranges and the
cross-parameter rules, e.g. `two_link` needs two joints), a refused value keeps the old one
and answers the reason, and an accepted one takes effect at the node's next cycle.  Every
node also has the ROS parameter `use_sim_time` (true only in lockstep; refused in realtime).
"""

_NOTES = {
    'plant': 'The simulated plant (`sim_plant`).  `model` is its physics: fixed for a run.',
    'reference': 'The reference trajectory per joint.',
    'estimator': 'The friction estimator.  `law` can be switched at run time; the new law '
                 'starts from the current estimate.',
    'controller': 'The control law and its friction feed-forward.',
    'recorder': 'The rosbag2 recorder (`launcher --record` sets these).',
}


def _cell(text: str) -> str:
    return text.replace('|', '\\|')


def _row(spec: ParamSpec) -> str:
    kind = spec.kind + (' (per joint)' if spec.per_joint else '')
    default = spec.default
    if isinstance(default, list):
        default = '[' + ', '.join(f'{v:g}' if isinstance(v, float) else str(v)
                                  for v in default) + ']'
    elif isinstance(default, float):
        default = f'{default:g}'
    flags = 'read-only' if spec.read_only else ''
    rng = spec.range_text().removeprefix('one of ')
    return (f'| `{spec.name}` | {kind} | {_cell(str(default))} | {_cell(rng)} | {flags} | '
            f'{_cell(spec.description)} |')


def render() -> str:
    """Return the text of docs/PARAMETERS.md."""
    out = [_INTRO]
    for section in LOOP_SECTIONS + ('recorder',):
        out += [f'## {section}', '', _NOTES[section], '',
                '| parameter | type | default | range / choices | | description |',
                '|---|---|---|---|---|---|']
        out += [_row(spec) for spec in SECTIONS[section]]
        out.append('')
    return '\n'.join(out)


def main(argv: list[str] | None = None) -> int:
    """Write the page to the file given (or print it)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv:
        Path(argv[0]).write_text(render())
    else:
        print(render(), end='')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
