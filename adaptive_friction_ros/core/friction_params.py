r"""
The plant's friction laws checked as a whole: a Coulomb level never below zero.

A negative level is not friction: it drives the joint it should brake (and the stick/slip
test of EQUATIONS.md section 1 means nothing for it).  :func:`check_friction_rules` refuses
the settings whose level goes below zero somewhere, with the exact bound where there is one:

* ``time_periodic``, :math:`k_c(t) = k_c + a \sin \omega t`: the amplitudes before and after
  ``kc_time_switch`` must not exceed the smallest ``kc`` (a joint's level is
  :math:`k_c - a` at its lowest; with ``kc_time_omega`` 0 the sine is 0 and any amplitude
  is allowed);
* ``position_periodic``, :math:`k_c(x) = k_c + \sum_i b_i \sin(2 \pi i x / L)`: the
  harmonics' sum taken at 4096 points of one period (its least value there, which is at or
  above the true minimum: a level that dips below zero between two points passes).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from adaptive_friction_ros.core.paramspec import ParameterError
import numpy as np

__all__ = ['check_friction_rules', 'lowest_harmonic_sum']

#: points of one spatial period at which kc(x)'s harmonics are summed
_POINTS = 4096


def lowest_harmonic_sum(harmonics: list[float]) -> float:
    r"""Return the least of :math:`\sum_i b_i \sin(2 \pi i k / 4096)` over k = 0..4095."""
    phase = np.arange(_POINTS) * (2.0 * math.pi / _POINTS)
    order = np.arange(1, len(harmonics) + 1)[:, None]
    return float(np.min(np.asarray(harmonics, dtype=float) @ np.sin(order * phase)))


def check_friction_rules(section: str, values: Mapping[str, Any]) -> None:
    """Refuse a friction law whose Coulomb level goes below zero (raise ParameterError)."""
    law = values.get('friction_law')
    if law not in ('time_periodic', 'position_periodic') or not values.get('kc'):
        return
    kc = min(values['kc'])
    if law == 'time_periodic' and values['kc_time_omega'] > 0.0:
        amplitude = max(values['kc_time_amplitudes'])
        if amplitude > kc:
            raise ParameterError(f'{section}.kc_time_amplitudes', (
                f'{values["kc_time_amplitudes"]}: kc(t) = kc + a sin(w t) would go below 0 '
                f'(kc {kc:g} - a {amplitude:g}); an amplitude must not exceed the smallest kc'))
    if law == 'position_periodic' and values['kc_position_harmonics']:
        low = lowest_harmonic_sum(list(values['kc_position_harmonics']))
        if kc + low < 0.0:
            raise ParameterError(f'{section}.kc_position_harmonics', (
                f'{values["kc_position_harmonics"]}: kc(x) = kc + sum b_i sin(2 pi i x / L) '
                f'would go below 0 (kc {kc:g}, least harmonic sum {low:.6g})'))
