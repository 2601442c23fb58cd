"""``python -m taptraj`` is the ``taptraj`` command."""

import sys

from taptraj.cli import main

sys.exit(main())
