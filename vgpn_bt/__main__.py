"""``python -m vgpn_bt`` is the ``vgpn`` command."""

import sys

from vgpn_bt.cli import main

sys.exit(main())
