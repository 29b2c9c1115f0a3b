"""Entry point of ``python3 -m omnid``."""
import sys

from omnid.cli import main

sys.exit(main())
