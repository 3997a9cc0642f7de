"""``python -m masnet_mj``: the same as the ``masnet-mj`` console script."""

import sys

from masnet_mj.cli import main

sys.exit(main())
