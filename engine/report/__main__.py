"""``python -m engine.report DIR [--quick]``."""

import sys

from engine.report.document import main

sys.exit(main())
