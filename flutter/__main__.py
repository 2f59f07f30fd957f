"""``python -m flutter`` runs the command-line interface."""
import sys

from flutter.app.cli import main

sys.exit(main())
