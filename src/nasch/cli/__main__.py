"""``python -m nasch.cli``: the ``nasch`` command, as ``python -m nasch`` runs it."""

import sys

from . import main

sys.exit(main())
