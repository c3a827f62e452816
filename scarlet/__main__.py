"""``python -m scarlet`` runs the command line."""

import sys

from scarlet.cli.main import main

if __name__ == "__main__":  # importing this module (e.g. to document it) runs nothing
    sys.exit(main())
