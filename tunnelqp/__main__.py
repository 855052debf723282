"""``python -m tunnelqp``: the ``tunnelqp`` command (:func:`tunnelqp.cli.main`)."""

import sys

from tunnelqp.cli import main

sys.exit(main())
