"""``python -m scarlet`` runs the command line."""

import sys

from scarlet.cli.main import main

sys.exit(main())
