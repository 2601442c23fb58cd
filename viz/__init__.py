"""taptraj's Rerun layer (installed as ``taptraj.viz``). See docs/rerun.md for the schema.

The physics never imports this package; the CLI hands results to a :class:`Recording`.
"""

from taptraj.viz.blueprint import default_blueprint
from taptraj.viz.log import Logger
from taptraj.viz.recording import Recording

__all__ = ["Logger", "Recording", "default_blueprint"]
