#!/usr/bin/env python
"""Per-stage and total controller step time (same as ``tunnelqp bench``; see tunnelqp.benchmark).

Usage::

    python scripts/bench_step.py [--scenarios corridor static] [--obstacles 5 20 50] [--json F]
"""

from __future__ import annotations

import sys

from tunnelqp.benchmark import main

if __name__ == "__main__":
    sys.exit(main())
