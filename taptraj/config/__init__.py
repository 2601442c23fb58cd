"""Typed YAML configuration: the ``object:`` and ``surface:`` blocks every taptraj file shares,
and the ``striker:`` block (the tapping device) of files that plan taps.

All quantities are SI (m, kg, s, rad). Blocks map one-to-one onto the pydantic models of
:mod:`~taptraj.config.objects` and :mod:`~taptraj.config.striker`; unknown keys (at every level,
the top included: see :data:`DOCUMENT_KEYS`), missing keys and out-of-range values are
:class:`~taptraj.errors.ConfigError` with a one-line message naming the file and the key path,
e.g. ``disk.yaml: object.radius: missing`` or ``disk.yaml: surfce: unknown top-level key (did
you mean 'surface'?)``.

Numbers (:mod:`~taptraj.config.blocks`). Every number is finite and inside a physical range (the
``RANGE_*`` constants, listed in the README's schema table): booleans are not numbers
(``radius: true`` is an error, not a 1 m disk), and ``.inf`` is accepted only where it is
documented (an unstoppable striker's mass, an unlimited top speed). Strings that spell numbers
(``1e-3``, which YAML 1.1 reads as a string) are numbers.

Files (:mod:`~taptraj.config.document`). :func:`read_yaml` reads only regular files of at most
:data:`MAX_FILE_BYTES` (never a FIFO, a device or a directory), refuses duplicate keys and nesting
deeper than :data:`MAX_DEPTH`, and turns every failure into one ConfigError line.

The names below are the configuration's public API, gathered from its modules.
"""

from taptraj.config.blocks import (MAX_POINTS, RANGE_G, RANGE_HEADING_RESOLUTION, RANGE_HEIGHT,  # noqa: F401
                                   RANGE_INERTIA_RATIO, RANGE_MASS, RANGE_MU, RANGE_RESOLUTION, RANGE_SIZE,
                                   RANGE_SPEED, RANGE_STRIKER_MU, RANGE_TORQUE_SCALE, RING_MAX_FRACTION, Block,
                                   Count, Real, dataclass_block, did_you_mean, format_validation_error, validate)
from taptraj.config.document import (DOCUMENT_KEYS, MAX_DEPTH, MAX_FILE_BYTES, check_keys, read_problem,  # noqa: F401
                                     read_yaml)
from taptraj.config.effects import EffectSpec, apply_effects, effect_pairs  # noqa: F401
from taptraj.config.objects import (ObjectSpec, SurfaceSpec, build_body, load_slider,  # noqa: F401
                                    slider_from_blocks)
from taptraj.config.striker import (StrikerSpec, angle_field, build_device, device_from_block,  # noqa: F401
                                    load_tap_problem)
from taptraj.errors import ConfigError  # noqa: F401
