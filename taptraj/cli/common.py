"""The pieces every subcommand shares, in three modules:

* :mod:`~taptraj.cli.arguments` — typed argument converters (finite numbers in stated ranges,
  angles with units, poses) and the registry of options several commands take;
* :mod:`~taptraj.cli.files` — output files checked before a run and written atomically (all or
  nothing);
* :mod:`~taptraj.cli.emit` — JSON, printed poses and the run's Rerun recording.

The subcommand modules import the names below from here.
"""

from taptraj.cli.arguments import (MAX_ANGLE, MAX_LENGTH, MAX_RATE, MAX_SAMPLES, MAX_SPEED, MAX_SPIN,  # noqa: F401
                                   MAX_WORKERS, SHARED_OPTIONS, PoseAction, add_command, add_recording_flags,
                                   angle, angular_rate, count, length, real, shared_parser, speed, triple)
from taptraj.cli.emit import emit_json, fmt_pose, open_recording, recording_note  # noqa: F401
from taptraj.cli.files import (OutputPath, Outputs, atomic_output, check_outputs, claim_files,  # noqa: F401
                               claim_folder, new_file, output_file, output_transaction, refuse_overwrite)
