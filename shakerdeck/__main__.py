"""Allow ``python -m shakerdeck``."""

import sys

from shakerdeck.cli import main

sys.exit(main())
