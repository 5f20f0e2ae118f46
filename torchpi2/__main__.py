"""``python -m torchpi2``: the ``train.py`` command line of an installed torchpi2."""

import sys

from torchpi2.cli import main

sys.exit(main())
