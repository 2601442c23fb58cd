"""taptraj's Rerun layer (installed as ``taptraj.viz``). See docs/rerun.md for the schema.

The physics never imports this package; the CLI hands results to a :class:`Recording`.
"""

from taptraj.viz.blueprint import BLUEPRINTS, blueprint_for
from taptraj.viz.log import Logger
from taptraj.viz.recording import Recording

__all__ = ["BLUEPRINTS", "Logger", "Recording", "blueprint_for"]
