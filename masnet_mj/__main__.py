"""``python -m masnet_mj``: the same as the ``masnet-mj`` console script."""

from masnet_mj.cli import console_main

console_main()
