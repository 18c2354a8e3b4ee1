"""``python -m dsh``: the ``dsh`` command line."""

import sys

from dsh.cli import main

sys.exit(main())
